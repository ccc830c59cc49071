# The instructor's verdict on an execution, as accepted by the judgment service.
std_msgs/Header header
string execution_id
bool correct
string comment
Correction[] corrections     # where the misplaced blocks belong (learnt from)
# The teaching session this belongs to ("": none named). A node of another session
# refuses it with a WARN (two graphs in one namespace must not mix; docs/graph.md).
string session_id
