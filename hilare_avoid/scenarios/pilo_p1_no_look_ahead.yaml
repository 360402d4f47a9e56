# P1 without look-ahead (seed-part1-avoid.md §5, [K] Fig. 2.2): pilo_p1_path_avoidance.yaml
# (the same polyline, corners, world and request) with Avoid's anticipation distance l_i = 0,
# so the attraction point is the current set-point, which runs into the unknown box
# (3,-1.5)-(3.6,-0.2) on the first leg; simulated laser and sonar.
# Expected (digest, oracle test_P1_without_look_ahead_the_box_is_a_deadlock): LOCAL_MINIMUM (or
# oscillation) in front of the box, no collision; the report is asserted.
# Measured: LOCAL_MINIMUM (from Avoid) at t = 20.1 s, axle (2.233, -0.101), heading 0.71 rad, in
# front of the box; minimum clearance 0.110 m, no collision.
name: pilo_p1_no_look_ahead
description: "P1, l_i = 0: the set-point inside the unknown box is a deadlock"
world: worlds/p1_polyline_box.yaml
profile: hilare2
start: {x: 0.0, y: 0.0, theta: 0.0}
modules: [loco, us, laser, avoid, pilo]
parameters: {avoid: {l_i: 0.0}}
script:
  - module: pilo
    request: execute
    args:
      avoidance: true
      corner_radius: 1.0
      path:
        poses:
          - {pose: {position: {x: 0.0, y: 0.0}}}
          - {pose: {position: {x: 6.0, y: 0.0}}}
          - {pose: {position: {x: 9.0, y: 3.0}}}
          - {pose: {position: {x: 13.0, y: 3.0}}}
    timeout: 150
    expect: LOCAL_MINIMUM
expect:
  no_collision: true
