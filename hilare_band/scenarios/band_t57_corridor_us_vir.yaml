# T5.7 with the known partitions also fed to the band through US_VIR (issue 6: "known through
# US_VIR"): US_VIR is given the map of the partitions and walls and casts its laser-type virtual
# rays (/us_vir/scan) from Loco's position; the band adds their segments to what the laser and
# the sonar show. Same assertions as band_t57_corridor.yaml; measured: OK at 82.7 s, clearance
# 0.691 m, 0.004 m off. (The band stops on a continuation near the goal and is restarted there
# with nothing left to execute: it used to wait for ever, see execution_finished.)
name: band_t57_corridor_us_vir
description: "T5.7 with the known partitions through US_VIR too"
world: worlds/corridor_t57.yaml
map: worlds/corridor_t57.yaml
profile: hilare2
start: {x: 1.5, y: 2.0, theta: 0.0}
modules: [loco, us, laser, us_vir, band]
parameters:
  us_vir: {laser_rays: true}
  band: {use_us_vir: true}
script:
  - module: band
    request: run
    args:
      path:
        header: {frame_id: odom}
        poses:
          - {pose: {position: {x: 1.5, y: 2.0}}}
          - {pose: {position: {x: 13.3, y: 2.0}}}
    timeout: 150
    expect: OK
expect:
  no_collision: true
  min_clearance: 0.3
  end_pose: {x: 13.3, y: 2.0, tolerance: 0.15}
