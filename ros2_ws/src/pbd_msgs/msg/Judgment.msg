# The instructor's verdict on an execution, as accepted by the judgment service.
std_msgs/Header header
string execution_id
bool correct
string comment
Correction[] corrections     # where the misplaced blocks belong (learnt from)
