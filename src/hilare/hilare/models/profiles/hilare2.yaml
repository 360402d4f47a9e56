# Hilare2 (LAAS), default simulation profile.
# Sources: [K] Khatib's thesis (annex B), [B] Bonnafous & Lamiraux 2003, [C] Casagrande 2012,
# through the digest ../shared/spec/seed-architecture.md (§3.1 sonars, §3.4 laser, §3.5 robot).
# Values marked "# guess" are not in the sources; the note says which proposal they follow.
# Units: metres, seconds, radians for speeds, degrees for every *_deg key.
name: hilare2
description: >-
  Hilare2 differential-drive base with a 32-sonar belt and a front horizontal laser;
  ideal odometry (see hilare2_drift for odometric errors).

# Rectangle, origin at the middle of the motor-wheel axis [K p. 73], assumed at its centre.
# Width 0.75 m is [B]; length 0.90 m is a guess (§3.5 table).
footprint:            # guess: 0.90 m long (§3.5), 0.75 m wide [B], axis at the centre (§3.1)
  - [0.45, 0.375]
  - [-0.45, 0.375]
  - [-0.45, -0.375]
  - [0.45, -0.375]
wheel_base: 0.60              # guess: motor-wheel axle E (§3.5 table)
wheel_radius: 0.10            # guess (§3.5 table)
v_max: 0.40                   # guess: m/s (§3.5 table; [K] gives the symbol only)
w_max: 0.8                    # guess: rad/s (§3.5 table)
a_max: 0.3                    # guess: m/s² (§3.5 table)
alpha_max: 0.6                # guess: rad/s² (§3.5 table)
control_point_distance: 0.30  # guess: dc ahead of the axis [K 1.5] (§3.5 table)

odometry:                     # ideal: odometry equals the ground truth
  right_radius_error: 0.0
  left_radius_error: 0.0
  wheel_base_error: 0.0

laser:
  x: 0.40                     # guess: "on the front part of the robot" [K B.3] (§3.4)
  y: 0.0                      # guess (§3.4)
  yaw_deg: 0.0                # guess: centred forward (§3.4)
  angle_min_deg: -90.0        # 180° horizontal scan [B], [C]
  angle_max_deg: 90.0
  angle_increment_deg: 0.5    # [B], [C]: 361 beams
  range_min: 0.1              # guess (§3.4 proposal 0.1-8 m)
  range_max: 8.0              # guess (§3.4; 5 m for Rackham-like tests [C])
  sigma: 0.015                # precision about 15 mm [B]
  rate_hz: 10.0               # guess (§3.4 proposal)
  frame_id: laser

sonar_model:
  cone_half_angle_deg: 15.0   # guess: narrowed 40 kHz receivers, [K] gives no number (§3.1)
  rays_per_cone: 5            # guess: [K] uses 3 rays (edges + axis) in US_VIR (§3.3)
  range_min: 0.15             # guess: MA40-class limits (§3.1)
  range_max: 4.0              # guess (§3.1)
  noise_sigma: 0.01           # guess: σ = 1 cm + 1 % of range (§3.1)
  noise_fraction: 0.01        # guess (§3.1)
  specular_critical_angle_deg: 25.0  # guess: reproduces the αm constraint (§3.1)
  crosstalk: false            # rebound between neighbours [K B.2], off by default (§3.1)
  period: 0.05                # poster refreshed every 50 ms [K p. 143]
  sound_speed: 343.0          # physics

# 32 sonars, four faces of eight [K Fig. B.1]; numbering, positions and axes are the §3.1
# reconstruction (counter-clockwise seen from above, eight per face evenly spaced over the
# face minus 5 cm margins, axes along the face normals): guesses except the count.
sonars:               # guess: layout of §3.1 (see hilare.models.robot.hilare2_sonar_layout)
  # front, right to left
  - {index: 27, face: front, x: 0.45, y: -0.325, yaw_deg: 0}
  - {index: 28, face: front, x: 0.45, y: -0.2321, yaw_deg: 0}
  - {index: 29, face: front, x: 0.45, y: -0.1393, yaw_deg: 0}
  - {index: 30, face: front, x: 0.45, y: -0.0464, yaw_deg: 0}
  - {index: 31, face: front, x: 0.45, y: 0.0464, yaw_deg: 0}
  - {index: 32, face: front, x: 0.45, y: 0.1393, yaw_deg: 0}
  - {index: 1, face: front, x: 0.45, y: 0.2321, yaw_deg: 0}
  - {index: 2, face: front, x: 0.45, y: 0.325, yaw_deg: 0}
  # left side, front to rear
  - {index: 3, face: left, x: 0.4, y: 0.375, yaw_deg: 90}
  - {index: 4, face: left, x: 0.2857, y: 0.375, yaw_deg: 90}
  - {index: 5, face: left, x: 0.1714, y: 0.375, yaw_deg: 90}
  - {index: 6, face: left, x: 0.0571, y: 0.375, yaw_deg: 90}
  - {index: 7, face: left, x: -0.0571, y: 0.375, yaw_deg: 90}
  - {index: 8, face: left, x: -0.1714, y: 0.375, yaw_deg: 90}
  - {index: 9, face: left, x: -0.2857, y: 0.375, yaw_deg: 90}
  - {index: 10, face: left, x: -0.4, y: 0.375, yaw_deg: 90}
  # rear, left to right
  - {index: 11, face: rear, x: -0.45, y: 0.325, yaw_deg: 180}
  - {index: 12, face: rear, x: -0.45, y: 0.2321, yaw_deg: 180}
  - {index: 13, face: rear, x: -0.45, y: 0.1393, yaw_deg: 180}
  - {index: 14, face: rear, x: -0.45, y: 0.0464, yaw_deg: 180}
  - {index: 15, face: rear, x: -0.45, y: -0.0464, yaw_deg: 180}
  - {index: 16, face: rear, x: -0.45, y: -0.1393, yaw_deg: 180}
  - {index: 17, face: rear, x: -0.45, y: -0.2321, yaw_deg: 180}
  - {index: 18, face: rear, x: -0.45, y: -0.325, yaw_deg: 180}
  # right side, rear to front
  - {index: 19, face: right, x: -0.4, y: -0.375, yaw_deg: -90}
  - {index: 20, face: right, x: -0.2857, y: -0.375, yaw_deg: -90}
  - {index: 21, face: right, x: -0.1714, y: -0.375, yaw_deg: -90}
  - {index: 22, face: right, x: -0.0571, y: -0.375, yaw_deg: -90}
  - {index: 23, face: right, x: 0.0571, y: -0.375, yaw_deg: -90}
  - {index: 24, face: right, x: 0.1714, y: -0.375, yaw_deg: -90}
  - {index: 25, face: right, x: 0.2857, y: -0.375, yaw_deg: -90}
  - {index: 26, face: right, x: 0.4, y: -0.375, yaw_deg: -90}
