# A set of feature names (used for alternatives that are just as consistent).
string[] features
