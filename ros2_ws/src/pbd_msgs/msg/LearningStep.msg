# One inspectable decision of the learner: a feature added, removed or kept, and why.
string phase                 # "sfs", "sbs", "exact", "jmi", "query", ...
string action                # "add", "remove", "keep", "select", "info"
string feature               # empty when the step concerns no single feature
string criterion             # "mi", "cmim", "su", "markov_blanket", "train_accuracy", ...
float64 score                # the criterion's value for this feature (NaN when none)
string reason                # one human-readable sentence
