# Pilo with avoidance (thesis Fig. A.4): a 9 m line executed through Avoid (RtPtCam, which
# memorises l_m = 3 m of set-points first) and Loco, past the thin wall of T2 that lies inside
# the clearing distance but does not block the way; simulated laser and sonar.
name: pilo_past_thin_wall
description: "Pilo -> Avoid (track) -> Loco along a 9 m line beside a thin wall"
world: worlds/t2_thin_wall.yaml
profile: hilare2
start: {x: 0.0, y: 0.0, theta: 0.0}
modules: [loco, us, laser, avoid, pilo]
script:
  - module: pilo
    request: execute
    args: {avoidance: true, from_robot: true, pieces: [{kind: 0, length: 9.0}]}
    timeout: 80
    expect: OK
expect:
  no_collision: true
  end_pose: {x: 9.0, y: 0.0, tolerance: 0.1}
