# Loco (hilare/loco/node.py LocoConfig). Speeds and accelerations come from the robot profile.
/loco:
  ros__parameters:
    period: 0.025             # control period [s]: 40 Hz, the loop rate of [B] on Hilare 2
    profile: hilare2
    odom_timeout: 0.2         # [s] older odometry stops the robot
    max_tracking_error: 1.0   # [m] track ends TRACKING_LOST beyond
    goal_tolerance: 0.03      # [m]
    k_x: 1.5                  # [1/s]
    k_y: 40.0                 # [1/m^2]
    k_theta: 3.0              # [1/s]
