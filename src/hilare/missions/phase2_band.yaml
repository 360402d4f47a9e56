# Mission phase 2 of 3 (issue 8; world mission_lab): Band. Band runs a planned straight path
# (7.525, 2.0) -> (18.825, 2.0) along the 4 m corridor and into the workshop; the crate the map
# does not have ((16.125-16.725) x (2.3-2.9), 0.6 m) intrudes 0.075 m into its swept width, as in
# T5.7 (band_t57_corridor.yaml). It is 8.2 m from the laser at the start (beyond its 8 m, and
# beyond the sonars' 4 m), so the initial band is feasible; the laser's segments show it on the
# way and the bubble band deforms south round it (the gap south of it is 2.3 m; the one north is
# open), and the robot executes the band (Loco tracks /band/ref) to the goal, 1.45 m in front of
# the workbench, the start of phase 3. The path's first pose is phase 1's expected end: a start a
# few cm / degrees off is accepted (within 0.5 m). Same module set and parameters as phases 1, 3.
# Asserted: OK, no collision, clearance >= 0.3 m, axle within 0.15 m / 0.1 rad of (18.825, 2.0, 0).
# Measured (2 runs, identical): OK at t = 65.9 s, end (18.829, 2.004, -0.015) 0.005 m off, largest
# deviation from the line 0.79 m (x = 16.9), minimum clearance 0.633 m (at the crate), 66.1 s of
# simulated time, 65-190 s of wall time (machine shared). Started at (7.49, 2.04, -0.04): OK,
# end (18.829, 2.006, -0.018), clearance 0.680 m, 66.9 s.
name: phase2_band
description: "mission phase 2: Band along the corridor into the workshop past an unknown crate"
world: mission_lab
map: mission_lab
profile: hilare2
start: {x: 7.525, y: 2.0, theta: 0.0}
modules: [loco, us, laser, us_vir, avoid, pilo, band, sbc]
parameters:
  us_vir: {laser_rays: true}
  avoid: {virtual_matching: true, eps_oc_min: 0.10, eps_oc_max: 0.10}
script:
  - module: band
    request: run
    args:
      path:
        header: {frame_id: odom}
        poses:
          - {pose: {position: {x: 7.525, y: 2.0}}}
          - {pose: {position: {x: 18.825, y: 2.0}}}
    timeout: 150
    expect: OK
expect:
  no_collision: true
  min_clearance: 0.3
  end_pose: {x: 18.825, y: 2.0, theta: 0.0, tolerance: 0.15, angle_tolerance: 0.1}
