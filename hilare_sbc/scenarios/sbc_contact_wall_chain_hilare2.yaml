# The "done when" plan of sbc_contact_wall_chain.yaml with the rectangular Hilare2 profile
# (0.90 x 0.75 m, axle at the centre, laser 0.40 m ahead) instead of the digest's disc. The
# gains are the disc's (config/sbc.yaml), unchanged. What the rectangle changes: its corners
# sweep a circle of 0.586 m when it turns on the spot, 0.136 m beyond its front, so the
# contact distance before the parallelize rotation is 0.25 m (0.15 on the disc, which turns
# within its outline): the rotation then keeps 0.11 m of clearance. The follow line is
# d_w + half width = 0.34 + 0.375 = 0.715 m from the wall. Harness, same plan: all OK, smallest
# clearance 0.133 m (in the rotation), end (4.770, -1.995, -1.632).
name: sbc_contact_wall_chain_hilare2
description: "SBC plan with the rectangular Hilare2: move_to_contact, parallelize, wall chain"
world: worlds/sbc_block.yaml
profile: hilare2
start: {x: 0.5, y: 1.45, theta: -1.5707963}
modules: [loco, us, laser, sbc]
script:
  - module: sbc
    request: plan
    args:
      task: block
      actions:
        - {kind: move_to_contact, max_travel: 1.0, contact_distance: 0.25, tolerance: 0.1}
        - {kind: parallelize, theta_min: 0.6, side: RIGHT}
        - kind: wall_follow
          walls:
            - {side: RIGHT, follow_distance: 0.34, blind_length: 3.0, search_length: 1.0,
               vertex_type: CONVEX, vertex_angle: 1.5707963, vertex_action: SWITCH_WALL}
            - {side: RIGHT, follow_distance: 0.34, blind_length: 2.0, search_length: 0.0,
               vertex_type: NONE, vertex_action: END_FOLLOW}
    timeout: 120
    expect: OK
expect:
  no_collision: true
  min_clearance: 0.1
  # round V1 = (4, 0) at R = 0.715; 2 m down the east wall (x = 4 + 0.715)
  end_pose: {x: 4.715, y: -2.0, theta: -1.5707963, tolerance: 0.1, angle_tolerance: 0.1}
