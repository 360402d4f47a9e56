# Band (thesis ch. 6-7, issue 6 "done when"): a planned straight path through a room; a box the
# planner did not know blocks it (it intrudes into the path's swept width) and is seen by the
# laser on the way (9.7 m ahead at the start, beyond the laser's 8 m); the bubble band deforms
# away from it (about 1.3 m) and the robot executes the band (execution controller and command,
# §7.3; Loco tracks /band/ref) to the goal without collision.
name: band_room_box
description: "Band run along a straight planner path past an unknown box"
world: worlds/long_room_box.yaml
profile: hilare2
start: {x: 2.0, y: 3.0, theta: 0.0}
modules: [loco, us, laser, band]
script:
  - module: band
    request: run
    args:
      path:
        header: {frame_id: odom}
        poses:
          - {pose: {position: {x: 2.0, y: 3.0}}}
          - {pose: {position: {x: 14.5, y: 3.0}}}
    timeout: 120
    expect: OK
expect:
  no_collision: true
  min_clearance: 0.5            # measured 0.92 m
  end_pose: {x: 14.5, y: 3.0, tolerance: 0.15}
