# T5.7 (seed-part3-band.md §6, [K] §§5.8-5.9, Figs. 5.8-5.9): full band execution with a
# differential-drive robot (Hilare2) in a 15 m x 4 m corridor with two partitions the planner
# knew and a 0.6 m box it did not, on the planned line after the first partition (intruding
# 0.075 m into its swept width; 8.4 m from the laser at the start, beyond its 8 m). The laser's
# segments and the sonar's side segments show the obstacles; the band deforms round the box when
# they arrive and the robot follows it to the goal. Asserted: OK at the goal, no collision,
# clearance (measured 0.717 m; 67 s of simulated time).
# The Fig. 5.9 analogue (laser points, segments, echoes, robot trace):
#   scripts/hilare scenario run hilare_band/scenarios/band_t57_corridor.yaml --record /tmp/t57
#   scripts/hilare plot /tmp/t57 -o t57.png
# Found: a box centred on the line (y 1.8-2.4) leaves the band BLOCKED with either metric: with
# Reeds-Shepp (R = 0.4 m) the 1.8 m beside it is narrower than a chain of R_min bubbles needs;
# with the diff-drive metric the bubble in front of the box feels a repulsion straight back
# (the box's face is nearest) and never slides off it.
name: band_t57_corridor
description: "T5.7: band execution in a corridor past an unknown box"
world: worlds/corridor_t57.yaml
profile: hilare2
start: {x: 1.5, y: 2.0, theta: 0.0}
modules: [loco, us, laser, band]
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
