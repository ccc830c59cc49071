# An axis-aligned box in the image, in pixels (x right, y down, origin the top-left corner
# of the top-left pixel). vision_msgs/BoundingBox2D has a Pose2D center (theta 0 here).
float64 center_x
float64 center_y
float64 size_x
float64 size_y
