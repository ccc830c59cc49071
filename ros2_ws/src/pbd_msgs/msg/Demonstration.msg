# A finished demonstration: one positive and (places - 1) negative instances per block.
std_msgs/Header header
string demonstration_id      # unique; a demonstration delivered twice is counted once
string scene_id
string instructor            # "random", "deliberate", "human", ...
string[] feature_names       # given once; every Instance.values follows this order
Instance[] instances
# The teaching session this belongs to ("": none named). A node of another session
# refuses it with a WARN (two graphs in one namespace must not mix; docs/graph.md).
string session_id
# Optional: how sure the observer was of each attribute reading, one entry per object of
# the scene (empty: not said, e.g. the truth observer, whose readings are the world's).
# Learners that do not use it ignore it.
ReadingScores[<=64] scores
