# Poster /avoid/state: what Avoid is doing this cycle.
std_msgs/Header header            # frame_id: "odom"
string request                    # running request ("goto", "track", ...) or empty
string state                      # NOMINAL / AVOIDANCE / SMOOTHING / BUFFERING / IDLE
string mode                       # rotational / classical
bool enabled                      # false: pass-through
float64 attraction_x              # attraction point q* (odom) [m]
float64 attraction_y
float64 min_distance              # body-to-obstacle [m] (inf when none)
uint32 active_obstacles           # obstacles inside their clearing distance
uint32 known_segments             # segments matched with US_VIR
uint32 unknown_segments
float64 d0c                       # current known-obstacle clearing distance [m]
float64 d0i                       # unknown-obstacle clearing distance [m]
float64 buffered_length           # RtPtCam memorised length [m]
float64 drift                     # [m]
uint64 rejected_measures          # NaN/inf segments and points dropped since start
