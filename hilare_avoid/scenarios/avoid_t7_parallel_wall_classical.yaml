# T7 (seed-part1-avoid.md §5, [K] Fig. 1.17): classical potential along the wall
# (-1, 0.825)-(12, 0.825), parallel to the path at 0.45 m from the body, inside d0, with
# simulated laser and sonar. Expected (digest): GOAL for both variants; the classical one moves
# away needlessly (prototype deviation 0.58 m, not asserted). Same request and goal tolerance
# as avoid_t7_parallel_wall_rotational.yaml. The oracle version is a strict xfail (the wall's
# repulsion at the goal moves the minimum 0.13 m off it).
# Measured: LOCAL_MINIMUM at t = 33.1 s, axle (9.708, -0.218), 0.22 m off; minimum clearance
# 0.351 m, no collision: a strict xfail (tests/test_avoid_pilo.py KNOWN_FAILURES).
name: avoid_t7_parallel_wall_classical
description: "T7: classical potential along a parallel wall inside d0"
world: worlds/t7_parallel_wall.yaml
profile: hilare2
start: {x: 0.0, y: 0.0, theta: 0.0}
modules: [loco, us, laser, avoid]
parameters: {avoid: {mode: classical}}
script:
  - {module: avoid, request: goto, args: {x: 10.0, y: 0.0, tolerance: 0.1}, timeout: 60, expect: OK}
expect:
  no_collision: true
  end_pose: {x: 9.7, y: 0.0, tolerance: 0.15}   # the axle, l_c = 0.3 m behind the goal
