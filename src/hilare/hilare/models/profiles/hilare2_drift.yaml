# Hilare2 with odometric errors, so that odometry drifts from the ground truth as on the real
# robot (separate odometric wheels [K Fig. B.1]). Everything else comes from hilare2.yaml.
name: hilare2_drift
extends: hilare2
description: Hilare2 with small odometric radius and axle errors (drifting odometry).
odometry:
  right_radius_error: 0.005    # guess: "small independent errors, e.g. 0.5 %" (§3.5)
  left_radius_error: -0.003    # guess (§3.5)
  wheel_base_error: 0.005      # guess (§3.5)
