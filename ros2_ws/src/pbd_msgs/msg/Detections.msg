# Everything the perception node found in one camera frame.
# header: the frame's stamp and frame_id (the camera's optical frame), as the image's.
std_msgs/Header header
Detection[<=64] detections
string<=1000 status          # "" when the frame was read; else what went wrong with it
