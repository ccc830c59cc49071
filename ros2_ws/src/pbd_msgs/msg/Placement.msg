# One block put onto a place, as it happened in the world.
string PLACED_BY_INSTRUCTOR=instructor
string PLACED_BY_ROBOT=robot

std_msgs/Header header
string scene_id
string block_id
string place_id
string placed_by             # PLACED_BY_INSTRUCTOR or PLACED_BY_ROBOT
bool success                 # false when the move failed; message says why
string message
geometry_msgs/Pose final_pose  # where the block came to rest
# The teaching session of the world it happened in ("": none named). A node of another
# session refuses it with a WARN (docs/graph.md).
string session_id
