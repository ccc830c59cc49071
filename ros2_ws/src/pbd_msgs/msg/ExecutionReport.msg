# The robot's execution of a task model in a refreshed scene.
std_msgs/Header header
string execution_id          # pass this to the judgment service
string scene_id
uint32 model_revision
ExecutedPlacement[] placements
bool success                 # every block decided and moved without error
string message
