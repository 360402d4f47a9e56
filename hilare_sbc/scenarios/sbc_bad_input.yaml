# SBC refuses impossible requests with a message, and the robot does not move: non-finite or
# out-of-range parameters (the core's request validation), a wall chain that does not end, a
# plan with one bad action (nothing of it runs), append and abandon without a plan.
name: sbc_bad_input
description: "SBC: invalid parameters refused with INVALID_PARAMETER and a message"
world: worlds/sbc_block.yaml
profile: disc.yaml
start: {x: 0.5, y: 1.3, theta: -1.5707963}
modules: [loco, us, laser, sbc]
script:
  - {module: sbc, request: turn, args: {dtheta: .nan}, expect: INVALID_PARAMETER}
  - {module: sbc, request: arc, args: {dtheta: 0.5, radius: -1.0}, expect: INVALID_PARAMETER}
  - {module: sbc, request: arc, args: {dtheta: 0.5, radius: 1.0, direction: SIDEWAYS},
     expect: INVALID_PARAMETER}
  - {module: sbc, request: move, args: {legs: []}, expect: INVALID_PARAMETER}
  - {module: sbc, request: move_to_contact,
     args: {max_travel: -1.0, contact_distance: 0.15, tolerance: 0.1},
     expect: INVALID_PARAMETER}
  - {module: sbc, request: parallelize, args: {theta_min: 7.0, side: RIGHT},
     expect: INVALID_PARAMETER}
  - module: sbc
    request: wall_follow
    args:
      walls:
        - {side: RIGHT, follow_distance: 0.34, blind_length: 3.0, search_length: 1.0,
           vertex_type: CONVEX, vertex_angle: 1.57, vertex_action: SWITCH_WALL}
    expect: INVALID_PARAMETER
  - module: sbc
    request: plan
    args:
      actions:
        - {kind: turn, dtheta: 0.5}
        - {kind: move_to_contact, max_travel: 1.0, contact_distance: 0.0, tolerance: 0.1}
    expect: INVALID_PARAMETER
  - {module: sbc, request: plan, args: {actions: [{kind: jump}]}, expect: INVALID_PARAMETER}
  - {module: sbc, request: plan, args: {actions: []}, expect: INVALID_PARAMETER}
  - {module: sbc, request: plan, args: {resume: true}, expect: NO_PLAN}
  - {module: sbc, request: append, args: {actions: [{kind: turn, dtheta: 0.5}]},
     expect: NO_PLAN}
  - {module: sbc, request: abandon, expect: NO_PLAN}
expect:
  no_collision: true
  end_pose: {x: 0.5, y: 1.3, theta: -1.5707963, tolerance: 0.005, angle_tolerance: 0.005}
