# Poster /us/echos (and /us_vir/echos, same type): one acquisition of the 32-sonar ring.
# Ranges follow REP-117: +inf when no echo came back within range_max (or the sensor did not
# fire this cycle), -inf below range_min, NaN for a faulty reading.
uint8 SIMULT = 0                  # every active sensor fires together
uint8 SELECT = 1                  # one sensor fires at a time, the others listen

std_msgs/Header header            # stamp: acquisition time; frame_id: "base_link"
uint8 mode
float32[] ranges                  # [m], one per sensor, index 0 = sensor 1
bool[] valid                      # finite echo within limits
bool[] fired                      # the sensor fired this cycle
float32[] sensor_x                # sensor poses in base_link [m, m, rad]
float32[] sensor_y
float32[] sensor_theta
float32[] point_x                 # echo points in base_link (NaN when not valid) [m]
float32[] point_y
float32 range_min
float32 range_max
float32 cone_half_angle           # [rad]
hilare_msgs/RobotPosition robot   # robot position at acquisition (odom frame)
