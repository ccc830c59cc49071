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
