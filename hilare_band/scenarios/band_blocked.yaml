# Band meets a wall across the room that the planner did not know (seen by the laser on the way):
# the bubble band cannot pass it (a bubble stays below R_min, §6.4) and reports BLOCKED; the robot
# brakes to rest well before the wall, without collision.
name: band_blocked
description: "Band run towards an unknown wall across the room: BLOCKED, robot stopped"
world: worlds/long_room_wall_across.yaml
profile: hilare2
start: {x: 2.0, y: 3.0, theta: 0.0}
modules: [loco, us, laser, band]
script:
  - module: band
    request: run
    args:
      path:
        poses:
          - {pose: {position: {x: 2.0, y: 3.0}}}
          - {pose: {position: {x: 14.5, y: 3.0}}}
    timeout: 60
    expect: BLOCKED
expect:
  no_collision: true
  end_pose: {x: 7.5, y: 3.0, tolerance: 1.0}   # measured 7.62: the front 3.6 m short of the wall
