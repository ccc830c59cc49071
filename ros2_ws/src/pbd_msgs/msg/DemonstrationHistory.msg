# Every demonstration the learner has stored, in arrival order (latched; republished on
# every change: a demonstration, an answer, a retraction, a new model).
std_msgs/Header header
DemonstrationRecord[] demonstrations
