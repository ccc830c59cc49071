# The observer's declared schema of its demonstrations (latched): the learner checks every
# Demonstration against it, not against the first one it happens to see.
std_msgs/Header header
string schema_id             # changes when the content does (a hash of it)
string[] feature_names       # the order of every Instance.values
FeatureDomain[] domains      # one per feature name, in the same order
bool one_positive_per_block  # every block of a demonstration has exactly one positive instance
# The features read from the camera (each also in feature_names); the others come from
# the scene's non-visual sensors, or all from the world's truth when this is empty.
string[] perceived_features
