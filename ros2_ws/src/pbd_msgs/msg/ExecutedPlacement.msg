# What the robot did with one block during an execution.
string block_id
string place_id              # empty when the model gave no place and the block stayed
string decision              # "unique", "most_confident", "no_place"
float64 confidence           # the model's positive fraction for the chosen pair
bool moved                   # the arm carried the block to the place
string error                 # why the move failed, empty on success
# Where the block went: as the robot believes (the camera's first frame after the
# execution, with source "camera"; with "truth" the robot takes the world's word) next to
# the world's truth (where the physics says it rests). Positions in the table frame, m.
string<=64 believed_place_id # the place the camera sees the block on ("": none, or not seen)
bool believed_seen           # the camera saw the block after the execution
geometry_msgs/Point believed_position
string<=64 true_place_id     # the place the world says the block rests on ("": none)
geometry_msgs/Point true_position
string<=512 disagreement     # "" when the robot's belief and the world agree; else what differs
