# T4 (seed-part1-avoid.md §5, [K] Fig. 1.10): rotational potential blocked at a 1.05 m corridor
# (3, +-0.525)-(6, +-0.525), goal (9, 0), with simulated laser and sonar. Expected (digest, oracle
# test_T4_corridor_widths): at w = 1.05 both variants blocked (prototype): LOCAL_MINIMUM at the
# entrance, no collision.
# Measured: LOCAL_MINIMUM at t = 12.0 s, axle (2.33, -0.03) before the entrance, minimum
# clearance 0.181 m, no collision.
name: avoid_t4_corridor_105_rotational
description: "T4: rotational potential blocked at a 1.05 m corridor"
world: worlds/t4_corridor_105.yaml
profile: hilare2
start: {x: 0.0, y: 0.0, theta: 0.0}
modules: [loco, us, laser, avoid]
parameters: {avoid: {mode: rotational}}
script:
  - {module: avoid, request: goto, args: {x: 9.0, y: 0.0}, timeout: 80, expect: LOCAL_MINIMUM}
expect:
  no_collision: true
