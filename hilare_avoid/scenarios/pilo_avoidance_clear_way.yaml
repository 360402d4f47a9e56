# Pilo with avoidance on a clear way (thesis Fig. A.4): Avoid memorises l_m = 3 m of the
# set-point stream, then passes it through (NOMINAL) to Loco; nothing comes within the
# clearing distance, so the robot follows the trajectory as planned.
name: pilo_avoidance_clear_way
description: "Pilo -> Avoid (track, pass-through) -> Loco on a 3.5 m line in the room"
world: empty_room
profile: hilare2
start: {x: 0.8, y: 1.2, theta: 0.0}
modules: [loco, us, laser, avoid, pilo]
script:
  - module: pilo
    request: execute
    args: {avoidance: true, from_robot: true, pieces: [{kind: 0, length: 3.5}]}
    timeout: 60
    expect: OK
expect:
  no_collision: true
  min_clearance: 0.3         # the west wall, 0.35 m behind the start
  end_pose: {x: 4.3, y: 1.2, theta: 0.0, tolerance: 0.05, angle_tolerance: 0.05}
