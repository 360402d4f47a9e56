# T7: rotational potential along a parallel wall inside d0
# (seed-part1-avoid.md §5), with simulated laser and sonar.
name: avoid_t7_parallel_wall_rotational
description: "T7: rotational potential along a parallel wall inside d0"
world: worlds/t7_parallel_wall.yaml
profile: hilare2
start: {x: 0.0, y: 0.0, theta: 0.0}
modules: [loco, us, laser, avoid]
parameters: {avoid: {mode: rotational}}
script:
  - {module: avoid, request: goto, args: {x: 10.0, y: 0.0, tolerance: 0.1}, timeout: 60, expect: OK}
# the wall, 0.45 m from the body, still repels at the goal: the control point settles about
# 5 cm off it, hence the 0.1 m goal tolerance
expect:
  no_collision: true
  end_pose: {x: 9.7, y: 0.0, tolerance: 0.15}   # the axle, l_c = 0.3 m behind the goal
