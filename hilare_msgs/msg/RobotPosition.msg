# Poster /loco/position: the odometric pose of base_link in the odom frame, and its speeds.
std_msgs/Header header            # stamp: time of the odometry; frame_id: "odom"
float64 x                         # [m]
float64 y                         # [m]
float64 theta                     # [rad], in (-pi, pi]
float64 v                         # linear speed [m/s]
float64 w                         # angular speed [rad/s]
