# Band refuses degenerate paths and a path through a wall the laser sees; the robot never moves.
name: band_bad_input
description: "Band: degenerate paths and an infeasible path are refused, the robot stays put"
world: worlds/room_box.yaml
profile: hilare2
start: {x: 1.5, y: 3.0, theta: 0.0}
modules: [loco, us, laser, band]
script:
  - {sleep: 0.5}
  - module: band
    request: build
    args: {path: {poses: [{pose: {position: {x: 1.5, y: 3.0}}}]}}
    expect: INVALID_PARAMETER
  - module: band
    request: build
    args:
      path: {poses: [{pose: {position: {x: 2.0, y: 3.0}}}, {pose: {position: {x: 2.0, y: 3.0}}}]}
    expect: INVALID_PARAMETER
  - module: band
    request: run
    args:
      path: {poses: [{pose: {position: {x: 1.5, y: 3.0}}}, {pose: {position: {x: .nan, y: 3.0}}}]}
    expect: INVALID_PARAMETER
  - module: band
    request: run
    args: {}
    expect: INVALID_PARAMETER
  - module: band
    request: set_tunables
    args: {v_max: -1.0}
    expect: INVALID_PARAMETER
  - module: band
    request: set_tunables
    args: {repulsion_gain: 2.5, v_max: 0.3}
    expect: OK
  # the laser sees the box 4.2 m ahead: a path ending inside it has no band
  - module: band
    request: run
    args:
      path: {poses: [{pose: {position: {x: 1.5, y: 3.0}}}, {pose: {position: {x: 6.0, y: 3.775}}}]}
    timeout: 10
    expect: NO_FEASIBLE_BAND
expect:
  no_collision: true
  end_pose: {x: 1.5, y: 3.0, tolerance: 0.01}
