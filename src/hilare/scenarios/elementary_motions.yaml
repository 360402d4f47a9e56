# Loco's elementary motions in an empty room: odometry against ground truth.
name: elementary_motions
description: move 1 m, turn 90 degrees, arc of 1.05 m radius ([K] table 4.x arcs), back off
world: empty_room
profile: hilare2
start: {x: 1.0, y: 1.2, theta: 0.0}
modules: [loco, us, laser]
script:
  - {module: loco, request: move, args: {distance: 1.0}, timeout: 15, expect: OK}
  - {module: loco, request: turn, args: {angle: 1.5707963}, timeout: 15, expect: OK}
  - {module: loco, request: arc, args: {angle: -1.5707963, radius: 1.05}, timeout: 20, expect: OK}
  - {module: loco, request: move, args: {distance: -0.5}, timeout: 15, expect: OK}
  - {module: loco, request: move, args: {distance: .nan}, expect: INVALID_PARAMETER}
expect:
  time_max: 30
  no_collision: true
  min_clearance: 0.2
  # (1, 1.2) -> move -> (2, 1.2) -> turn left -> arc right about (3.05, 1.2) -> (3.05, 2.25)
  # heading +x -> back 0.5 m; the unknown box (x >= 3.9) stays clear of the footprint
  end_pose: {x: 2.55, y: 2.25, theta: 0.0, tolerance: 0.05, angle_tolerance: 0.03}
  odometry_error_max: 0.005
