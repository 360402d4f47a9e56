# Abandon (A of SBCM, §4.2; digest §5.5 stress variant) in the middle of a wall follow: the
# robot stops by damping only and the plan replies ABORTED; it then stays where it stopped.
name: sbc_abandon
description: "SBC: a plan abandoned during a wall follow stops the robot and replies ABORTED"
world: worlds/sbc_block.yaml
profile: disc.yaml
start: {x: 0.0, y: 0.64, theta: 0.0}
modules: [loco, us, laser, sbc]
script:
  - module: sbc
    request: plan
    id: follow
    wait: false
    args:
      actions:
        - kind: wall_follow
          walls:
            - {side: RIGHT, follow_distance: 0.34, blind_length: 3.0, search_length: 1.0,
               vertex_type: CONVEX, vertex_angle: 1.5707963, vertex_action: END_FOLLOW}
  - {sleep: 5.0}
  - {module: sbc, request: abandon, expect: OK}
  - {join: follow, timeout: 10, expect: ABORTED}
  - {sleep: 2.0}
expect:
  no_collision: true
  min_clearance: 0.2
  # 5 s accelerating to 0.3 m/s along the wall, then the damping stop (about 0.15 m)
  end_pose: {x: 1.46, y: 0.64, tolerance: 0.15}
