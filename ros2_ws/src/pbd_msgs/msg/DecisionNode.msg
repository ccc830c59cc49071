# One node of a flattened ID3 decision tree; TaskModel.tree[0] is the root.
# An inner node tests `feature`: the child for value branch_values[k] is tree[children[k]].
# A value not seen in training falls back to this node's `label` (its majority class).
string feature               # empty for a leaf
string[] branch_values
uint32[] children            # indices into TaskModel.tree, parallel to branch_values
uint8 label                  # predicted class at a leaf; fallback class at an inner node
float64 positive_fraction    # share of training instances reaching this node that are positive
uint32 samples               # training instances reaching this node
