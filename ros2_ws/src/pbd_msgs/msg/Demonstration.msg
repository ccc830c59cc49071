# A finished demonstration: one positive and (places - 1) negative instances per block.
std_msgs/Header header
string demonstration_id      # unique; a demonstration delivered twice is counted once
string scene_id
string instructor            # "random", "deliberate", "human", ...
string[] feature_names       # given once; every Instance.values follows this order
Instance[] instances
