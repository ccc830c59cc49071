# One value an attribute may have, and how sure the reader is of it.
# Shaped as vision_msgs/ObjectHypothesis {string class_id, float64 score}.
string<=64 class_id          # the attribute's value, e.g. "red", "circle", "large"
float64 score                # in [0, 1]; the scores of one reading add up to 1
