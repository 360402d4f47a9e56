# Mission HVL (thesis fig. 4.8, tables 4.2 and 4.3) on the digest §5.4 synthetic world: the go
# plan from A to B (three walls chained on the fly, a corridor wall followed past the
# unmodelled Note2 box), then the return plan. Angle signs as the digest resolved them; d_c
# 0.15 m instead of the printed 0.07 (the digest's "known issue": after an oblique 7 cm contact
# the ideal turn and arc bring a disc robot within about 1 cm of the wall). About 284 s of
# simulated time (103 s of wall time on the loaded 2-core machine, in-process stepping), so
# in tests/test_sbc_node.py under `make scenarios` only; or run it with
# `hilare scenario run hilare_sbc/scenarios/sbc_hvl.yaml`. Measured: all 22 replies OK, no
# collision (smallest clearance 0.062 m, past the Note2 box), back 0.42 m from A.
name: sbc_hvl
description: "SBC mission HVL: A to B and back, 22 actions"
world: worlds/hvl.yaml
profile: disc.yaml
start: {x: 0.095, y: 2.428, theta: 3.1415927}
modules: [loco, us, laser, sbc]
script:
  - module: sbc
    request: plan
    args:
      task: go
      actions:
        - {kind: move, legs: [{dtheta: 1.58, length: 1.74}]}
        - {kind: turn, dtheta: 0.87}
        - {kind: move_to_contact, max_travel: 0.75, contact_distance: 0.15, tolerance: 0.1}
        - {kind: turn, dtheta: 0.34}
        - {kind: arc, dtheta: 0.35, radius: 1.05}
        - kind: wall_follow
          walls:
            - {side: RIGHT, follow_distance: 0.34, blind_length: 2.6, search_length: 0.87,
               vertex_type: CONVEX, vertex_angle: 1.51, vertex_action: SWITCH_WALL}
            - {side: RIGHT, follow_distance: 0.34, blind_length: 5.22, search_length: 0.38,
               vertex_type: CONVEX, vertex_angle: 1.57, vertex_action: SWITCH_WALL}
            - {side: RIGHT, follow_distance: 0.34, blind_length: 0.29, search_length: 0.0,
               vertex_type: NONE, vertex_action: END_FOLLOW}
        - {kind: arc, dtheta: 0.34, radius: 1.05}
        - {kind: turn, dtheta: 0.43}
        - {kind: move_to_contact, max_travel: 0.27, contact_distance: 0.15, tolerance: 0.1}
        - {kind: turn, dtheta: -0.43}
        - {kind: arc, dtheta: -0.34, radius: 1.05}
        - kind: wall_follow
          walls:
            - {side: LEFT, follow_distance: 0.34, blind_length: 14.11, search_length: 2.70,
               vertex_type: CONVEX, vertex_angle: 1.57, vertex_action: END_FOLLOW}
        - {kind: move, legs: [{dtheta: 0.0, length: 0.43}]}
        - {kind: arc, dtheta: 0.34, radius: 1.05}
        - {kind: move, legs: [{dtheta: 0.02, length: 0.60}, {dtheta: 0.46, length: 0.27}]}
    timeout: 500
    expect: OK
  - module: sbc
    request: plan
    args:
      task: return
      actions:
        - {kind: turn, dtheta: -2.60}
        - {kind: move_to_contact, max_travel: 0.79, contact_distance: 0.21, tolerance: 0.1}
        - {kind: turn, dtheta: -0.75}
        - {kind: arc, dtheta: -0.56, radius: 1.05}
        - kind: wall_follow
          walls:
            - {side: LEFT, follow_distance: 0.34, blind_length: 16.62, search_length: 1.57,
               vertex_type: CONVEX, vertex_angle: 1.57, vertex_action: SWITCH_WALL}
            - {side: LEFT, follow_distance: 0.34, blind_length: 4.83, search_length: 0.77,
               vertex_type: CONVEX, vertex_angle: 1.51, vertex_action: SWITCH_WALL}
            - {side: LEFT, follow_distance: 0.34, blind_length: 1.35, search_length: 0.0,
               vertex_type: NONE, vertex_action: END_FOLLOW}
        - {kind: arc, dtheta: -0.56, radius: 1.05}
        - {kind: move, legs: [{dtheta: -0.22, length: 2.87}]}
    timeout: 400
    expect: OK
expect:
  no_collision: true
  # back within 0.5 m of A (digest §5.4: the planner's circular goal uncertainty)
  end_pose: {x: 0.095, y: 2.428, tolerance: 0.5}
