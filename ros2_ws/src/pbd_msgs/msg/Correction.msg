# Where a block the robot misplaced belongs (given with a wrong verdict).
string block_id
string place_id
