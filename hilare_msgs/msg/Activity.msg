# One activity (a running instance of an execution request), as shown in the control poster and
# in every execution request's feedback (the intermediate reply).
uint32 id
string request                    # execution request name, e.g. "count_to"
string task                       # execution task that steps its codels
hilare_msgs/ActivityState state
hilare_msgs/Report report         # last report (final once state is ETHER or ZOMBIE)
string interrupted_by             # "<request>#<id>" of the interrupter, or "abort", or empty
builtin_interfaces/Time started   # when the activity left INIT (zero while in INIT)
uint64 steps                      # codel steps run so far
