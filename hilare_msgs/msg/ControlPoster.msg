# /<module>/control: the module's state, published on every change and periodically.
uint8 RUNNING = 0
uint8 ZOMBIE = 1

std_msgs/Header header
string module
uint8 module_state
hilare_msgs/Report last_report         # report of the last request handled by the control part
hilare_msgs/TaskInfo[] tasks
hilare_msgs/Activity[] activities      # activities not yet back in ETHER
uint64 requests_received
uint64 requests_rejected               # requests answered with a failure report before any codel ran
