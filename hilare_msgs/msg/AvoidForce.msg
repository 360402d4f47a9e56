# Poster /avoid/force: the forces of the last cycle at the control point (odom frame).
std_msgs/Header header            # frame_id: "odom"
float64 control_x                 # control point position [m]
float64 control_y
float64 attraction_x              # F_g
float64 attraction_y
float64 repulsion_x               # sum of F_rep
float64 repulsion_y
float64 torque                    # sum of F_phi (rotational mode)
float64 v                         # resulting command [m/s]
float64 w                         # [rad/s]
