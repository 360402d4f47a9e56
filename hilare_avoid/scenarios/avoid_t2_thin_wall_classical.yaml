# T2: classical potential past a thin wall beside the path
# (seed-part1-avoid.md §5), with simulated laser and sonar.
name: avoid_t2_thin_wall_classical
description: "T2: classical potential past a thin wall beside the path"
world: worlds/t2_thin_wall.yaml
profile: hilare2
start: {x: 0.0, y: 0.0, theta: 0.0}
modules: [loco, us, laser, avoid]
parameters: {avoid: {mode: classical}}
script:
  - {module: avoid, request: goto, args: {x: 9.0, y: 0.0}, timeout: 60, expect: OK}
expect:
  no_collision: true
  end_pose: {x: 8.7, y: 0.0, tolerance: 0.15}   # the axle, l_c = 0.3 m behind the goal
