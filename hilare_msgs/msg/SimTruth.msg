# Ground truth of the simulator, for tests and plots: /sim/truth (not visible to modules).
std_msgs/Header header            # frame_id: "map"
float64 x
float64 y
float64 theta
float64 v
float64 w
float64 clearance                 # footprint-to-obstacle distance [m] (0 when touching)
bool collision                    # the footprint touches an obstacle now
uint32 collisions                 # collisions since start
bool cmd_stale                    # the last cmd_vel is too old: the robot is held still
