# The sensors' posters on known geometry: sonar modes, monitoring, virtual echoes.
name: sensor_views
description: US in Simult and Select modes, a monitor that fires at a wall, US_VIR on the map
world: empty_room
profile: hilare2
start: {x: 1.5, y: 2.5, theta: 0.0}
map: empty_room
modules: [loco, us, laser, us_vir]
script:
  - {module: us, request: set_mode, args: {mode: 1, sensors: [11, 12, 13]}, expect: OK}
  - {sleep: 0.5}
  - {module: us, request: set_mode, args: {mode: 0}, expect: OK}
  - {module: us, request: set_mode, args: {mode: 7}, expect: INVALID_PARAMETER}
  # sensors 30 and 31 face the unknown box 1.95 m ahead: moving forward makes them fire
  - {module: us, request: monitor, args: {sensors: [30, 31], condition: 0, threshold: 1.0,
                                          timeout: 20}, wait: false, id: box_close}
  - {module: loco, request: move, args: {distance: 1.2}, timeout: 15, expect: OK}
  - {join: box_close, timeout: 5, expect: OK}
  - {module: us_vir, request: set_mode, args: {mode: 1, resolution: 0.05}, expect: OK}
  - {sleep: 0.3}
expect:
  no_collision: true
  posters_written: [/us/echos, /us/segments, /laser/segments, /us_vir/echos, /loco/position]
