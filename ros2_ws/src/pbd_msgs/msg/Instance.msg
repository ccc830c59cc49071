# One labelled block-place pair of a demonstration.
uint8 LABEL_NEGATIVE=0
uint8 LABEL_POSITIVE=1

string block_id
string place_id
string[] values              # one per Demonstration.feature_names entry, as text
uint8 label                  # LABEL_POSITIVE: the instructor put the block on this place
