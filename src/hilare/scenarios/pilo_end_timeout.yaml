# Pilo gives up on a tracker that never replies: Loco is held to 1 cm/s (a base that cannot
# keep up: a blocked wheel, a slipping floor) and tolerates any tracking error, so its track
# never ends; once the stream is over and the robot has moved less than end_progress in
# end_timeout, Pilo stops Loco and ends with TIMEOUT, saying why.
name: pilo_end_timeout
description: "Pilo: a 1 m line that the base (held to 1 cm/s) cannot follow ends in TIMEOUT"
world: empty_room
profile: hilare2
start: {x: 0.8, y: 1.0, theta: 0.0}
modules: [loco, pilo]
parameters:
  loco: {max_tracking_error: 100.0}
  pilo: {end_timeout: 1.0, end_progress: 0.2}
script:
  - {module: loco, request: set_speed_limits,
     args: {v_max: 0.01, w_max: 0.5, a_max: 0.3, alpha_max: 0.6}, expect: OK}
  - module: pilo
    request: execute
    args: {from_robot: true, pieces: [{kind: 0, length: 1.0}]}
    timeout: 30
    expect: TIMEOUT
  - {sleep: 5.0}   # still at 1 cm/s, the robot would be 5 cm further: it must stand
expect:
  no_collision: true
  # about 5 s at 1 cm/s, then stopped by Pilo: a few centimetres from the start
  end_pose: {x: 0.85, y: 1.0, tolerance: 0.02}
