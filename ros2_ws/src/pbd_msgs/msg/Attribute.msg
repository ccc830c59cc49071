# One named attribute of a scene object, as text (every attribute is categorical).
# name is the bare attribute ("background_color", "f3"); the learner's feature name
# prefixes it with the object's role ("object.background_color", "place.f3").
string name
string value
