# Pilo without avoidance: a line, a left arc and a line become set-points on /pilo/ref that
# Loco tracks; then bad trajectories are refused with a message.
name: pilo_trajectory
description: "Pilo: line 1.5 m, arc r = 1 m of 90 degrees, line 1.5 m; bad input refused"
world: empty_room
profile: hilare2
start: {x: 0.8, y: 1.0, theta: 0.0}
modules: [loco, us, laser, pilo]
script:
  - module: pilo
    request: execute
    args:
      from_robot: true
      pieces:
        - {kind: 0, length: 1.5}
        - {kind: 1, radius: 1.0, angle: 1.5707963}
        - {kind: 0, length: 1.5}
    timeout: 40
    expect: OK
  - {module: pilo, request: execute, args: {from_robot: true, pieces: [{kind: 0, length: -1.0}]},
     expect: INVALID_PARAMETER}
  - {module: pilo, request: execute, args: {}, expect: INVALID_PARAMETER}
expect:
  no_collision: true
  min_clearance: 0.1
  # (0.8, 1.0) -> (2.3, 1.0) -> arc left about (2.3, 2.0) -> (3.3, 2.0, pi/2) -> (3.3, 3.5)
  end_pose: {x: 3.3, y: 3.5, theta: 1.5707963, tolerance: 0.05, angle_tolerance: 0.05}
