# What the robot did with one block during an execution.
string block_id
string place_id              # empty when the model gave no place and the block stayed
string decision              # "unique", "most_confident", "no_place"
float64 confidence           # the model's positive fraction for the chosen pair
bool moved                   # the arm carried the block to the place
string error                 # why the move failed, empty on success
