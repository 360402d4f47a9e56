# T4: classical potential blocked at a 1.15 m corridor
# (seed-part1-avoid.md §5), with simulated laser and sonar.
name: avoid_t4_corridor_classical
description: "T4: classical potential blocked at a 1.15 m corridor"
world: worlds/t4_corridor_115.yaml
profile: hilare2
start: {x: 0.0, y: 0.0, theta: 0.0}
modules: [loco, us, laser, avoid]
parameters: {avoid: {mode: classical}}
script:
  - {module: avoid, request: goto, args: {x: 9.0, y: 0.0}, timeout: 80, expect: LOCAL_MINIMUM}
expect:
  no_collision: true
