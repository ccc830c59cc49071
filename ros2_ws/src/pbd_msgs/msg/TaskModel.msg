# The promising feature subset and the task model built on it (latched on ~/model).
std_msgs/Header header
uint32 revision              # increases with every published model
string strategy              # "paper", "jmi", "exact", "robust"
string[] subset              # the promising feature subset
float64[] scores             # one per subset entry: the score it was selected with
float64 train_accuracy       # on the placements the model believes (all but suspects), 0..1
bool has_test_accuracy       # false for the first demonstration
float64 test_accuracy        # previous model on the newest demonstration, 0..1
uint32 demonstrations        # demonstrations seen (each counted once)
bool converged               # train and test accuracy both 1.0
DecisionNode[] tree          # the classifier over `subset`; empty when no model yet
LearningStep[] steps         # what the last update did
FeatureSubset[] alternatives # other subsets of the same size consistent with every demonstration
Suspect[] suspects           # placements believed to be mistakes, most confident first
# False when the search stopped at its deadline (robust): the subset is the best one
# found, not proven cheapest, and the next update carries on.
bool certain true
float64 cost                 # robust: the reported explanation's cost in bits (NaN: none)
float64 cost_lower_bound     # robust: proven lower bound on the least cost (NaN: none)
string last_demonstration_id
# The id of the Question the learner waits on with this model ("": none open);
# the executor acts only on a model with no open question.
string open_question_id
# The teaching session this belongs to ("": none named). A node of another session
# refuses it with a WARN (two graphs in one namespace must not mix; docs/graph.md).
string session_id
