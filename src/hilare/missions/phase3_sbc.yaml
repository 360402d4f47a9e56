# Mission phase 3 of 3 (issue 8; world mission_lab): SBC. The plan of
# sbc_contact_wall_chain_hilare2.yaml on the workbench (a known 3.6 x 3.2 m block: west face
# x = 20.275, y 0.8-4.0; convex corner V = (20.275, 4.0); north face y = 4.0): move to contact
# with its west face (0.25 m, the rectangle's corners then clear it when it turns), parallelize
# with it on the RIGHT (now heading north), follow it and, in the vertex window [1.5, 2.5] m
# (V is 2.0 m ahead), switch to the north face round V at R = d_w + half width = 0.715 m, follow
# that one 2.5 m and end. Starts where phase 2 ends (18.825, 2.0, 0): move_to_contact takes up
# a few cm / degrees of difference. Same module set and parameters as phases 1, 2.
# Asserted: OK, no collision, clearance >= 0.1 m, end within 0.1 m / 0.1 rad of (22.775, 4.715, 0)
# (2.5 m along the north face, on the follow line).
# Measured (3 runs, identical): OK at t = 40.7 s, end (22.760, 4.752, -0.040), 0.040 m off,
# minimum clearance 0.133 m (in the parallelize rotation), 40.9 s of simulated time, 17-80 s of
# wall time (machine shared). Started at (18.86, 1.96, 0.04): OK, end (22.754, 4.752, -0.041),
# clearance 0.147 m, 40.5 s.
name: phase3_sbc
description: "mission phase 3: SBC plan round the workbench (contact, parallelize, wall chain)"
world: mission_lab
map: mission_lab
profile: hilare2
start: {x: 18.825, y: 2.0, theta: 0.0}
modules: [loco, us, laser, us_vir, avoid, pilo, band, sbc]
parameters:
  us_vir: {laser_rays: true}
  avoid: {virtual_matching: true, eps_oc_min: 0.10, eps_oc_max: 0.10}
script:
  - module: sbc
    request: plan
    args:
      task: workbench
      actions:
        - {kind: move_to_contact, max_travel: 1.0, contact_distance: 0.25, tolerance: 0.1}
        - {kind: parallelize, theta_min: 0.6, side: RIGHT}
        - kind: wall_follow
          walls:
            - {side: RIGHT, follow_distance: 0.34, blind_length: 1.5, search_length: 1.0,
               vertex_type: CONVEX, vertex_angle: 1.5707963, vertex_action: SWITCH_WALL}
            - {side: RIGHT, follow_distance: 0.34, blind_length: 2.5, search_length: 0.0,
               vertex_type: NONE, vertex_action: END_FOLLOW}
    timeout: 120
    expect: OK
expect:
  no_collision: true
  min_clearance: 0.1
  end_pose: {x: 22.775, y: 4.715, theta: 0.0, tolerance: 0.1, angle_tolerance: 0.1}
