# Poster /sbc/state: what the SBC sequencer is doing this cycle.
std_msgs/Header header                    # frame_id: "odom"
string request                            # running execution request ("plan", "turn"...) or empty
string plan_status                        # IDLE, RUNNING, DONE, SUSPENDED, ABANDONED
uint32 index                              # current (or last) action of the plan
uint32 plan_length
string action                             # its request name (SBC_WALL_FOLLOW...)
string task
string phase
float64 v                                 # set-point written to /sbc/ref [m/s]
float64 w                                 # [rad/s]
hilare_msgs/SbcValue[] info
