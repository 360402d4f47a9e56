# T5 (seed-part1-avoid.md §5, [K] Fig. 1.15): simple avoidance with the dynamic d0, rotational
# potential, box (4.0,-1.5)-(4.6, y_top = -0.25) (the T3 world), goal (9, 0), with simulated
# laser and sonar. Asserted: GOAL, no collision, and the minimum body-to-obstacle distance
# >= d_nc = 0.10 m (p1 guarantees non-collision below it; the oracle test asserts the same).
# The classical variant on this box is avoid_t3_box_classical.yaml (the same run: LOCAL_MINIMUM).
# The per-segment phi and the effective clearance are measured by the oracle test only (the
# scenario format has no such expectation).
# Measured: OK at t = 31.4 s, minimum clearance 0.251 m, axle (8.663, 0.049), no collision.
name: avoid_t5_box_rotational
description: "T5: rotational avoidance of a box, distance kept >= d_nc"
world: worlds/t3_box.yaml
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
