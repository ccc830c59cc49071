# The robot asks the instructor whether a feature matters for the task.
std_msgs/Header header
string question_id
string feature
string reason
