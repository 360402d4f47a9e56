# Loco's odometry drifts from the ground truth with the hilare2_drift profile (odometric wheel
# radii +0.5 % / -0.3 %, axle +0.5 %): a 1.5 m square, driven by odometry, does not close.
# First order, per 1.5 m leg the odometric heading turns by 1.5 * 0.008 / 0.603 = 0.020 rad
# (so the true path curves the other way, about 1.5 * 0.020 / 2 = 0.015 m sideways), and each
# 90 degree turn is short by about 0.004 * pi/2 = 0.006 rad: after four legs and three turns the
# true pose is some 0.05-0.1 m from where odometry believes it is.
name: odometry_drift
description: a 1.5 m square on a drifting odometry (hilare2_drift); truth and odometry part
world: empty_room
profile: hilare2_drift
start: {x: 1.5, y: 1.2, theta: 0.0}
modules: [loco]
script:
  - {module: loco, request: move, args: {distance: 1.5}, timeout: 15, expect: OK}
  - {module: loco, request: turn, args: {angle: 1.5707963}, timeout: 15, expect: OK}
  - {module: loco, request: move, args: {distance: 1.5}, timeout: 15, expect: OK}
  - {module: loco, request: turn, args: {angle: 1.5707963}, timeout: 15, expect: OK}
  - {module: loco, request: move, args: {distance: 1.5}, timeout: 15, expect: OK}
  - {module: loco, request: turn, args: {angle: 1.5707963}, timeout: 15, expect: OK}
  - {module: loco, request: move, args: {distance: 1.5}, timeout: 15, expect: OK}
expect:
  time_max: 60
  no_collision: true
  odometry_error_min: 0.03
  odometry_error_max: 0.25
