# The robot's execution of a task model in a refreshed scene.
std_msgs/Header header
string execution_id          # pass this to the judgment service
string scene_id
uint32 model_revision
ExecutedPlacement[<=16] placements   # one per block of the scene, in scene order
bool success                 # every block decided and moved without error
string message
# The teaching session this belongs to ("": none named). A node of another session
# refuses it with a WARN (two graphs in one namespace must not mix; docs/graph.md).
string session_id
# What the robot planned from: "truth" (the world's scene) or "camera" (the detections).
string<=16 source
uint32 disagreements         # placements whose belief and truth differ (their disagreement)
