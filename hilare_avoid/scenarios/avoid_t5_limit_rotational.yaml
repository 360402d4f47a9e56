# T5 limit case (seed-part1-avoid.md §5, [K] Fig. 1.15): rotational potential, box
# (4.0,-1.5)-(4.6,-0.05), a face almost centred on the path to (9, 0), with simulated laser and
# sonar. Expected for both variants (and the oracle test): LOCAL_MINIMUM, no collision, a
# regression guard for the well detector.
# Measured: LOCAL_MINIMUM at t = 13.7 s, axle (3.08, 0.01), heading 0.29 rad, minimum clearance
# 0.379 m, no collision.
name: avoid_t5_limit_rotational
description: "T5 limit: rotational potential stuck in front of a box almost centred on the path"
world: worlds/t5_box_limit.yaml
profile: hilare2
start: {x: 0.0, y: 0.0, theta: 0.0}
modules: [loco, us, laser, avoid]
parameters: {avoid: {mode: rotational}}
script:
  - {module: avoid, request: goto, args: {x: 9.0, y: 0.0}, timeout: 80, expect: LOCAL_MINIMUM}
expect:
  no_collision: true
