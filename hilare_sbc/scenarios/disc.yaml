# The digest §5 simulation robot of the SBC scenarios (hilare_sbc.harness.circular_profile):
# a disc of radius 0.3 m (wheel base E = 0.6 m, so the vertex-rounding radius R = d_w + E/2),
# v_max 0.4 m/s, w_max 0.6 rad/s, a_max 0.3 m/s², alpha_max 0.8 rad/s², l_c 0.3 m, with
# Hilare2's four faces of eight sonars on the square around it and the laser in front.
# The SBC gains (config/sbc.yaml) were tuned on this robot.
extends: hilare2
name: hilare2_disc
description: digest §5 simulation robot, a disc of radius 0.3 m
footprint:                    # 24-gon of radius 0.3 m
  - [0.300000, 0.000000]
  - [0.289778, 0.077646]
  - [0.259808, 0.150000]
  - [0.212132, 0.212132]
  - [0.150000, 0.259808]
  - [0.077646, 0.289778]
  - [0.000000, 0.300000]
  - [-0.077646, 0.289778]
  - [-0.150000, 0.259808]
  - [-0.212132, 0.212132]
  - [-0.259808, 0.150000]
  - [-0.289778, 0.077646]
  - [-0.300000, 0.000000]
  - [-0.289778, -0.077646]
  - [-0.259808, -0.150000]
  - [-0.212132, -0.212132]
  - [-0.150000, -0.259808]
  - [-0.077646, -0.289778]
  - [-0.000000, -0.300000]
  - [0.077646, -0.289778]
  - [0.150000, -0.259808]
  - [0.212132, -0.212132]
  - [0.259808, -0.150000]
  - [0.289778, -0.077646]
wheel_base: 0.6
v_max: 0.4
w_max: 0.6
a_max: 0.3
alpha_max: 0.8
control_point_distance: 0.3
laser:
  x: 0.25                     # radius - 0.05
sonars:                       # numbered like Hilare2 (front 27..2, left 3..10, rear 11..18,
                              # right 19..26), eight per face over ±0.22 m
  - {index: 27, face: front, x: 0.3, y: -0.2200, yaw_deg: 0}
  - {index: 28, face: front, x: 0.3, y: -0.1571, yaw_deg: 0}
  - {index: 29, face: front, x: 0.3, y: -0.0943, yaw_deg: 0}
  - {index: 30, face: front, x: 0.3, y: -0.0314, yaw_deg: 0}
  - {index: 31, face: front, x: 0.3, y: 0.0314, yaw_deg: 0}
  - {index: 32, face: front, x: 0.3, y: 0.0943, yaw_deg: 0}
  - {index: 1, face: front, x: 0.3, y: 0.1571, yaw_deg: 0}
  - {index: 2, face: front, x: 0.3, y: 0.2200, yaw_deg: 0}
  - {index: 3, face: left, x: 0.2200, y: 0.3, yaw_deg: 90}
  - {index: 4, face: left, x: 0.1571, y: 0.3, yaw_deg: 90}
  - {index: 5, face: left, x: 0.0943, y: 0.3, yaw_deg: 90}
  - {index: 6, face: left, x: 0.0314, y: 0.3, yaw_deg: 90}
  - {index: 7, face: left, x: -0.0314, y: 0.3, yaw_deg: 90}
  - {index: 8, face: left, x: -0.0943, y: 0.3, yaw_deg: 90}
  - {index: 9, face: left, x: -0.1571, y: 0.3, yaw_deg: 90}
  - {index: 10, face: left, x: -0.2200, y: 0.3, yaw_deg: 90}
  - {index: 11, face: rear, x: -0.3, y: 0.2200, yaw_deg: 180}
  - {index: 12, face: rear, x: -0.3, y: 0.1571, yaw_deg: 180}
  - {index: 13, face: rear, x: -0.3, y: 0.0943, yaw_deg: 180}
  - {index: 14, face: rear, x: -0.3, y: 0.0314, yaw_deg: 180}
  - {index: 15, face: rear, x: -0.3, y: -0.0314, yaw_deg: 180}
  - {index: 16, face: rear, x: -0.3, y: -0.0943, yaw_deg: 180}
  - {index: 17, face: rear, x: -0.3, y: -0.1571, yaw_deg: 180}
  - {index: 18, face: rear, x: -0.3, y: -0.2200, yaw_deg: 180}
  - {index: 19, face: right, x: -0.2200, y: -0.3, yaw_deg: -90}
  - {index: 20, face: right, x: -0.1571, y: -0.3, yaw_deg: -90}
  - {index: 21, face: right, x: -0.0943, y: -0.3, yaw_deg: -90}
  - {index: 22, face: right, x: -0.0314, y: -0.3, yaw_deg: -90}
  - {index: 23, face: right, x: 0.0314, y: -0.3, yaw_deg: -90}
  - {index: 24, face: right, x: 0.0943, y: -0.3, yaw_deg: -90}
  - {index: 25, face: right, x: 0.1571, y: -0.3, yaw_deg: -90}
  - {index: 26, face: right, x: 0.2200, y: -0.3, yaw_deg: -90}
