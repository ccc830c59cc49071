# A node's visible status: what it did with its last input, errors included.
uint8 OK=0
uint8 WARN=1
uint8 ERROR=2

std_msgs/Header header
string node
uint8 level
string subject               # the id the status is about (demonstration, execution, ...)
string message
