# The tabletop world: blocks on the left, places on the right (latched on ~/scene).
std_msgs/Header header
string scene_id              # changes on every reset
uint64 seed                  # the seed the scene was sampled from (0 when given explicitly)
SceneObject[] blocks
SceneObject[] places
# The teaching session of the world that shows it ("": none named; a proposal: the
# proposer's). A node of another session refuses it with a WARN (docs/graph.md).
string session_id
