# P1 + P2 (seed-part1-avoid.md §5, [K] Figs. 2.2 and 2.11): Pilo executes the polyline
# (0,0)-(6,0)-(9,3)-(13,3) (a nav_msgs/Path, corners blended) with avoidance: Avoid tracks
# /pilo/ref (RtPtCam) and has Loco track /avoid/ref, past an unknown box on the first leg and
# another beside the third, with simulated laser and sonar.
name: pilo_p1_path_avoidance
description: "P1/P2: trajectory with avoidance past two unknown boxes"
world: ../worlds/p1_polyline_box.yaml
profile: hilare2
start: {x: 0.0, y: 0.0, theta: 0.0}
modules: [loco, us, laser, avoid, pilo]
script:
  - module: pilo
    request: execute
    args:
      avoidance: true
      corner_radius: 1.0
      path:
        poses:
          - {pose: {position: {x: 0.0, y: 0.0}}}
          - {pose: {position: {x: 6.0, y: 0.0}}}
          - {pose: {position: {x: 9.0, y: 3.0}}}
          - {pose: {position: {x: 13.0, y: 3.0}}}
    timeout: 150
    expect: OK
expect:
  no_collision: true
  end_pose: {x: 13.0, y: 3.0, tolerance: 0.15}
