# A stored demonstration in the learner's history.
string demonstration_id
string instructor
string scene_id
bool retracted               # the whole demonstration is taken back
PlacementRecord[] placements
