# One object the perception node found in a camera frame: a block or a place.
# Shaped after vision_msgs/Detection2D (id, bbox, results): see docs/graph.md.
string<=128 id               # tracking id, stable across frames ("block-3", "place-1")
string<=16 kind              # "block" or "place"
BoundingBox2D bbox           # pixels
geometry_msgs/Point position # in the table frame ("table"), metres: the object's centre
AttributeReading[<=8] attributes   # one per Table I attribute that has a look
