# The final reply of one SBC action (a step of a plan, or a single-action request).
uint32 index                              # position in the plan (0-based)
string action                             # SBC_TURN, SBC_MOVE, SBC_ARC, SBC_MOVE_TO_CONTACT,
                                          # SBC_PARALLELIZE, SBC_WALL_FOLLOW, SBC_FOLLOW_CORRIDOR
string task                               # label given with the plan (e.g. its environment model)
hilare_msgs/Report report                 # OK, or CONTACT_NOT_FOUND, VERTEX_NOT_FOUND, ...
string phase                              # phase the action ended in
builtin_interfaces/Time started           # node clock
builtin_interfaces/Time ended
hilare_msgs/RobotPosition start_pose      # odometric (odom frame)
hilare_msgs/RobotPosition end_pose
hilare_msgs/SbcValue[] info               # the action's last progress numbers
