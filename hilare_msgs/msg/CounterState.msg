# Poster /counter/state of the demonstration module "counter".
std_msgs/Header header
int64 value
int64 step                        # increment applied at each step of the count task
