# T1: a U-shaped trap: the potential well is detected
# (seed-part1-avoid.md §5), with simulated laser and sonar.
name: avoid_t1_u_trap
description: "T1: a U-shaped trap: the potential well is detected"
world: worlds/t1_u_trap.yaml
profile: hilare2
start: {x: 0.0, y: 0.0, theta: 0.0}
modules: [loco, us, laser, avoid]
parameters: {avoid: {mode: rotational}}
script:
  - {module: avoid, request: goto, args: {x: 7.0, y: 0.0}, timeout: 80, expect: LOCAL_MINIMUM}
expect:
  no_collision: true
