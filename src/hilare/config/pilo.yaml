# Pilo (hilare/pilo/node.py PiloConfig). Speeds and accelerations come from the robot profile.
/pilo:
  ros__parameters:
    period: 0.05              # [s] set-point period
    profile: hilare2
    position_timeout: 0.3     # [s]
    corner_radius: 0.5        # [m] default blend radius for Path goals
    reference_max_age: 0.3    # [s] the tracker stops when /pilo/ref is older
    end_timeout: 20.0         # [s] after the last set-point, without end_progress of motion
    end_progress: 0.2         # [m] the robot moving this far restarts end_timeout
