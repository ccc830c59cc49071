# The robot's open question to the instructor (latched; an empty question_id: none open).
# The model that waits for the answer names it in TaskModel.open_question_id.
uint8 KIND_NONE=0
uint8 KIND_FEATURE=1         # "Does <feature> matter?"            answers: yes, no, skip
uint8 KIND_PLACEMENT=2       # "... you put <block> on <place> ... Was that a mistake?"
                             #                                    answers: mistake, intended, skip
std_msgs/Header header
string question_id
uint8 kind
string text                  # the question, as a sentence
string reason                # why the robot asks
string feature               # KIND_FEATURE
string demonstration_id      # KIND_PLACEMENT: the suspected placement ...
string block_id
string place_id              # ... where the instructor put the block
string suggested_place_id    # where the rest of the evidence points ("" none)
float64 confidence           # the learner's probability that it was a mistake
# The teaching session of the learner that asks ("": none named). A node of another
# session refuses it with a WARN (docs/graph.md).
string session_id
