# T6 (seed-part1-avoid.md §5, [K] Fig. 1.16): classical potential between two boxes,
# (4,-2)-(4.6,-0.2) and (4,1.6)-(4.6,3.1), with simulated laser and sonar. Expected (digest
# prototype, oracle test): LOCAL_MINIMUM from the symmetric push of the first box, no collision.
# Measured: LOCAL_MINIMUM at t = 14.0 s, axle (3.14, 0.00), minimum clearance 0.411 m, no
# collision.
name: avoid_t6_two_boxes_classical
description: "T6: classical potential stuck in front of the first of two boxes"
world: worlds/t6_two_boxes.yaml
profile: hilare2
start: {x: 0.0, y: 0.0, theta: 0.0}
modules: [loco, us, laser, avoid]
parameters: {avoid: {mode: classical}}
script:
  - {module: avoid, request: goto, args: {x: 9.0, y: 0.0}, timeout: 80, expect: LOCAL_MINIMUM}
expect:
  no_collision: true
