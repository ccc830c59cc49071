# The robot's execution of a task model in a refreshed scene.
std_msgs/Header header
string execution_id          # pass this to the judgment service
string scene_id
uint32 model_revision
ExecutedPlacement[] placements
bool success                 # every block decided and moved without error
string message
# The teaching session this belongs to ("": none named). A node of another session
# refuses it with a WARN (two graphs in one namespace must not mix; docs/graph.md).
string session_id
