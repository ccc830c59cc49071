# A placement the learner believes was a mistake: one block of one demonstration.
string demonstration_id
string block_id
string place_id              # where the instructor put it
string suggested_place_id    # where the rest of the evidence points ("" none)
float64 confidence           # the learner's probability that it was a mistake
