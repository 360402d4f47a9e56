# T4: rotational potential through a 1.15 m corridor
# (seed-part1-avoid.md §5), with simulated laser and sonar. Near the exit the laser sees only
# the last centimetres of each wall, left over by segmentation as tens of points: each run of
# them is one obstacle (Avoid's point_run_gap), else their summed forces stall the robot.
name: avoid_t4_corridor_rotational
description: "T4: rotational potential through a 1.15 m corridor"
world: worlds/t4_corridor_115.yaml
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
