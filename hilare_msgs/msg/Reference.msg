# A reference (set-point) for Loco to track: posters /pilo/ref, /avoid/ref, /sbc/ref, /band/ref.
# Loco servoes the robot on (x, y, theta) with (v, w) as feed-forward; a reference with only
# speeds (pose_valid false) is a velocity command.
std_msgs/Header header            # stamp: the time the set-point is for; frame_id: "odom"
float64 x
float64 y
float64 theta
float64 v                         # [m/s]
float64 w                         # [rad/s]
bool pose_valid                   # false: track (v, w) only
bool last                         # the final set-point of the stream: stop there
