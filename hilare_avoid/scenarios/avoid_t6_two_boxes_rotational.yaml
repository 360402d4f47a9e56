# T6 (seed-part1-avoid.md §5, [K] Fig. 1.16): rotational potential between two boxes,
# (4,-2)-(4.6,-0.2) and (4,1.6)-(4.6,3.1), a 1.8 m gap offset from the path, with simulated
# laser and sonar. Expected (digest, oracle test): GOAL through the gap, no collision (the
# oracle's peak |y| of about 0.7 m is not asserted: the format has no deviation expectation).
# Measured: OK at t = 32.6 s, minimum clearance 0.236 m, axle (8.663, 0.049), no collision.
name: avoid_t6_two_boxes_rotational
description: "T6: rotational potential through the gap between two boxes"
world: worlds/t6_two_boxes.yaml
profile: hilare2
start: {x: 0.0, y: 0.0, theta: 0.0}
modules: [loco, us, laser, avoid]
parameters: {avoid: {mode: rotational}}
script:
  - {module: avoid, request: goto, args: {x: 9.0, y: 0.0}, timeout: 80, expect: OK}
expect:
  no_collision: true
  min_clearance: 0.10   # d_nc (eq. 1.17)
  end_pose: {x: 8.7, y: 0.0, tolerance: 0.15}   # the axle, l_c = 0.3 m behind the goal
