# One move of a place_blocks goal: what a pick_place goal's result would say of it.
string block_id
string place_id
bool success                 # the block rests on the place
bool moved                   # the block was picked (false: the move was refused)
string message
Placement placement          # as published on placements (empty when not moved)
string rests_on              # the place the moved block rests on now, by the physics ("": none)
