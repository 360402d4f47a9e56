# T4 (seed-part1-avoid.md §5, [K] Fig. 1.10): rotational potential through a 1.30 m corridor (3,
# +-0.650)-(6, +-0.650), goal (9, 0), with simulated laser and sonar. Expected (digest, oracle
# test_T4_corridor_widths): at w = 1.30 both variants pass: GOAL, no collision, clearance >= d_nc,
# axle at the goal.
# Measured: OK at t = 26.9 s, minimum clearance 0.146 m, axle (8.660, 0.012), no collision.
name: avoid_t4_corridor_130_rotational
description: "T4: rotational potential through a 1.30 m corridor"
world: worlds/t4_corridor_130.yaml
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
