# T3 (seed-part1-avoid.md §5, [K] Fig. 1.9): classical potential (phi^2 = 1, no torque) in front
# of the box (4.0,-1.5)-(4.6,-0.25) whose corner intrudes 0.125 m into the swept width, with
# simulated laser and sonar. Expected (digest §5 T3, oracle test_T3_...): the force points
# straight back, an exactly symmetric local minimum: LOCAL_MINIMUM, no collision.
# Measured: LOCAL_MINIMUM at t = 14.0 s, axle at x = 3.14 m on the line (heading 0), minimum
# clearance 0.411 m, no collision.
name: avoid_t3_box_classical
description: "T3: classical potential stuck in front of a box intruding into the swept width"
world: worlds/t3_box.yaml
profile: hilare2
start: {x: 0.0, y: 0.0, theta: 0.0}
modules: [loco, us, laser, avoid]
parameters: {avoid: {mode: classical}}
script:
  - {module: avoid, request: goto, args: {x: 9.0, y: 0.0}, timeout: 80, expect: LOCAL_MINIMUM}
expect:
  no_collision: true
  min_clearance: 0.10   # d_nc (eq. 1.17)
