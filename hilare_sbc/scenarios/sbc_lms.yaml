# Mission LMS (thesis fig. 4.7, table 4.1) on the digest §5.3 synthetic room, through ROS: the
# sensor-based return to Init. The plan is sent in two parts, the second concatenated (C of
# SBCM, §4.2) while the first runs; it must continue with no gap. Signs of the angles as the
# digest resolved them; the robot is the digest §5 disc.
name: sbc_lms
description: "SBC mission LMS: move, contact, parallelize, wall follow to a convex corner, move"
world: worlds/lms_room.yaml
profile: disc.yaml
start: {x: 0.312, y: 2.429, theta: -3.131}
modules: [loco, us, laser, sbc]
script:
  - module: sbc
    request: plan
    id: lms
    wait: false
    args:
      task: lms-1
      actions:
        - kind: move
          legs: [{dtheta: 1.05, length: 0.64}, {dtheta: 0.51, length: 0.87}]
        - {kind: move_to_contact, max_travel: 0.7, contact_distance: 0.15, tolerance: 0.17}
        - {kind: parallelize, theta_min: 0.6, side: RIGHT}
  - {sleep: 2.0}
  - module: sbc
    request: append
    args:
      task: lms-2
      actions:
        - kind: wall_follow
          walls:
            - {side: RIGHT, follow_distance: 0.51, blind_length: 2.86, search_length: 0.67,
               vertex_type: CONVEX, vertex_angle: 1.5707963, vertex_action: END_FOLLOW}
        - kind: move
          legs: [{dtheta: 0.0, length: 0.43}, {dtheta: -0.90, length: 1.72},
                 {dtheta: -0.76, length: 1.13}, {dtheta: -0.93, length: 0.65}]
    expect: OK
  - {join: lms, timeout: 150, expect: OK}
expect:
  no_collision: true
  min_clearance: 0.1
  end_pose: {x: 4.045, y: -2.003, theta: -2.59, tolerance: 0.15, angle_tolerance: 0.1}
