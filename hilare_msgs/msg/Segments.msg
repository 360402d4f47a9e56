# Posters /laser/segments and /us/segments: segmented obstacles in base_link at `header.stamp`.
# Laser re-expresses the last scan's segments in the current robot frame every period;
# `acquired` tells when the underlying measures were taken.
std_msgs/Header header            # frame_id: "base_link"
builtin_interfaces/Time acquired  # time of the acquisition the segments come from
hilare_msgs/RobotPosition robot   # robot position (odom) the segments are expressed at: at
                                  # acquisition, or the current one when re-expressed (Laser)
hilare_msgs/Segment2D[] segments
float32[] point_x                 # leftover point obstacles in base_link [m]
float32[] point_y
uint32 rejected_measures          # NaN/inf/out-of-range measures dropped in this acquisition
