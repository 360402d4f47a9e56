# The "done when" plan of the SBC issue in the simulator, with Loco, US and Laser: move to
# contact with the block's top wall, parallelize with it on the right, follow it to the convex
# corner V1 = (4, 0) (vertex window [3, 4] m), switch to the east wall on the fly (round V1 at
# R = d_w + E/2 = 0.64 m) and follow that one for L1 = 2 m to the end (digest §5.2 WC-1).
name: sbc_contact_wall_chain
description: "SBC plan: move_to_contact, parallelize, wall_follow (convex Switch_Wall, End_Follow)"
world: worlds/sbc_block.yaml
profile: disc.yaml
start: {x: 0.5, y: 1.3, theta: -1.5707963}
modules: [loco, us, laser, sbc]
script:
  - module: sbc
    request: plan
    args:
      task: block
      actions:
        - {kind: move_to_contact, max_travel: 1.0, contact_distance: 0.15, tolerance: 0.1}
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
  # contact: centre at y = 0.3 + 0.15 (+ Δd); round V1 at R = 0.64; 2 m down the east wall
  end_pose: {x: 4.64, y: -2.0, theta: -1.5707963, tolerance: 0.1, angle_tolerance: 0.1}
  posters_written: [/sbc/ref, /sbc/state]
