# Mission HVTL (thesis fig. 4.9; digest §5.5) on the synthetic world worlds/hvtl.yaml: one
# long trip planned on two environment models. The controller starts task 1 (map 1: the HVL go
# plan from A to B, as in sbc_hvl.yaml) with S and, while it runs (during its first wall
# follow), sends task 2 (map 2: the side corridor below B and the room it opens into) with C.
# Task 2: turn down the corridor, follow it 1.6 m, relocalise by a contact with its east wall,
# then follow that wall (on the left) round the convex corner (-12.375, -12) into the room and
# 2 m along the room's top wall. The plan replies once, after all 21 actions; the harness test
# hilare_sbc/test/test_sbc_hvtl.py checks the same mission without ROS (with the failure and
# abandon variants). End nominal (in map 1): (-10.375, -12.64, 0).
name: sbc_hvtl
description: "SBC mission HVTL: two tasks on two maps, the second concatenated while the first runs"
world: worlds/hvtl.yaml
profile: disc.yaml
start: {x: 0.095, y: 2.428, theta: 3.1415927}
modules: [loco, us, laser, sbc]
script:
  - module: sbc
    request: plan
    id: hvtl
    wait: false
    args:
      task: map1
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
  - {sleep: 40.0}
  - module: sbc
    request: append
    args:
      task: map2
      actions:
        - {kind: turn, dtheta: 0.69}
        - {kind: follow_corridor, length: 1.6}
        - {kind: turn, dtheta: 0.6}
        - {kind: move_to_contact, max_travel: 1.6, contact_distance: 0.3, tolerance: 0.1}
        - {kind: turn, dtheta: -0.6}
        - kind: wall_follow
          walls:
            - {side: LEFT, follow_distance: 0.34, blind_length: 1.0, search_length: 1.5,
               vertex_type: CONVEX, vertex_angle: 1.57, vertex_action: SWITCH_WALL}
            - {side: LEFT, follow_distance: 0.34, blind_length: 2.0, search_length: 0.0,
               vertex_type: NONE, vertex_action: END_FOLLOW}
    expect: OK
  - {join: hvtl, timeout: 400, expect: OK}
expect:
  no_collision: true
  end_pose: {x: -10.375, y: -12.64, theta: 0.0, tolerance: 0.15, angle_tolerance: 0.1}
