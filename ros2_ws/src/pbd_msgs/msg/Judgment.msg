# The instructor's verdict on an execution, as accepted by the judgment service.
std_msgs/Header header
string execution_id
bool correct
string comment
