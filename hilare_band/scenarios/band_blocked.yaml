# Band meets a box right across its planned line (seen by the laser on the way): the bubble band
# cannot pass it (a bubble stays below R_min, §6.4) and reports BLOCKED; the robot brakes to rest
# well before the box, without collision.
name: band_blocked
description: "Band run towards a box across the planned line: BLOCKED, robot stopped"
world: worlds/long_room_crate_across.yaml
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
  end_pose: {x: 5.0, y: 3.0, tolerance: 1.5}   # stopped at least 5 m before the box
