# A block or a place of the tabletop scene.
uint8 KIND_BLOCK=0
uint8 KIND_PLACE=1

string id                    # unique within a scene: "block_0".."block_4", "place_0".."place_3"
uint8 kind                   # KIND_BLOCK or KIND_PLACE
geometry_msgs/Pose pose      # in the world frame, metres
Attribute[] attributes       # every Table I attribute, the 10 redundant ones included
