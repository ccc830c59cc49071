# What the camera says about one Table I attribute of one object: a score for every value.
# vision_msgs has one list of hypotheses per detection; we have one per attribute.
string<=64 attribute         # the bare attribute name: "background_color", "size", ...
ObjectHypothesis[<=16] results   # best first
