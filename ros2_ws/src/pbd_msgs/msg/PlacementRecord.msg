# One block of a stored demonstration, as the learner sees it now.
string block_id
string place_id              # where the instructor put it
bool retracted               # taken back (pbd demos retract), with its demonstration or alone
bool suspected               # the learner believes it was a mistake
string suggested_place_id    # when suspected: where the rest of the evidence points
float64 confidence           # when suspected: the learner's probability that it was a mistake
string answer                # the instructor's answer about it ("mistake", "intended", "skip" or "")
