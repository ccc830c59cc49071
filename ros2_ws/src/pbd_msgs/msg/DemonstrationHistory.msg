# Every demonstration the learner has stored, in arrival order (latched; republished on
# every change: a demonstration, an answer, a retraction, a new model).
std_msgs/Header header
DemonstrationRecord[] demonstrations
# The teaching session of the learner's store ("": none named). A node of another session
# refuses it with a WARN (docs/graph.md).
string session_id
