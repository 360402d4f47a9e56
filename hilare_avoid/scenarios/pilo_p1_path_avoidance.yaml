# P1 + P2 (seed-part1-avoid.md §5, [K] Figs. 2.2 and 2.11): Pilo executes the polyline
# (0,0)-(6,0)-(9,3)-(13,3) (a nav_msgs/Path, corners blended) with avoidance: Avoid tracks
# /pilo/ref (RtPtCam) and has Loco track /avoid/ref, past an unknown box on the first leg and
# another beside the third, with simulated laser and sonar. Avoid starts once l_m = 3 m is
# memorised and falls further behind on each detour, so the robot reaches the end about 25 s
# after Pilo's last set-point (Pilo waits while the robot keeps moving).
name: pilo_p1_path_avoidance
description: "P1/P2: trajectory with avoidance past two unknown boxes"
world: worlds/p1_polyline_box.yaml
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
  min_clearance: 0.10   # d_nc (eq. 1.17): measured 0.118 m
  end_pose: {x: 13.0, y: 3.0, tolerance: 0.15}
