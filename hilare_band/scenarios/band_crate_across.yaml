# Band (thesis ch. 6-7): as band_room_box, but the unknown box lies right across the planned line
# (y in [2.95, 3.55]); the band slides off it (below R_min for a few seconds, within
# blocked_cycles) and the robot goes round it to the goal without collision.
name: band_crate_across
description: "Band run along a straight planner path round an unknown box across it"
world: worlds/long_room_crate_across.yaml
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
    timeout: 150
    expect: OK
expect:
  no_collision: true
  min_clearance: 0.3
  end_pose: {x: 14.5, y: 3.0, tolerance: 0.15}
