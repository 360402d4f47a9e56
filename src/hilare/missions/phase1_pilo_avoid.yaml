# Mission phase 1 of 3 (issue 8; world src/hilare/hilare/models/worlds/mission_lab.yaml): Pilo with
# Avoid. Pilo executes an absolute trajectory of pieces at 0.3 m/s with avoidance: from office A
# (1.525, 7.0) heading south, 5 m straight through door A (1.05 m, x 1.00-2.05 at y = 4) into the
# corridor, a quarter turn on the spot at (1.525, 2.0), then 6 m east along y = 2 past the trolley
# the map does not have ((2.9-3.5) x (0.6-1.8), intruding 0.175 m into the swept width, as P1's
# box). Avoid tracks /pilo/ref (RtPtCam) and has Loco track /avoid/ref; US_VIR casts laser-type
# virtual rays on the known map and Avoid matches its segments against them (the walls and
# furniture are known: d0c = d_p + eps_oc = 0.25 m), as pilo_p4_salle_leave_a.yaml. Band and SBC
# run idle (same module set and parameters as phases 2 and 3, so that the three make one mission).
# Asserted: OK, no collision, clearance >= 0.05 m, axle within 0.15 m / 0.1 rad of (7.525, 2.0, 0),
# the start of phase 2.
# Measured (3 runs, identical): OK at t = 55.1 s, end (7.536, 2.000, -0.001) 0.011 m off, minimum
# clearance 0.116 m (at the trolley; 0.14-0.15 m at the door jambs), 55.3 s of simulated time,
# 20-100 s of wall time (machine shared, load 1-7). Started at (1.56, 6.96, -1.53): the same end,
# clearance and time.
# Found while designing: the door 2 m after a first leg whose detour (trolley in the office)
# leaves the robot approaching it at -72 deg ends LOCAL_MINIMUM before the door (as T4 at 1.05 m);
# the trolley 2.0-2.5 m before the end left the heading 0.24 / 0.11 rad off (the detour's return
# is slow): it is now 4.3 m before the end.
name: phase1_pilo_avoid
description: "mission phase 1: Pilo+Avoid out of the office through its 1.05 m door, past a trolley"
world: mission_lab
map: mission_lab
profile: hilare2
start: {x: 1.525, y: 7.0, theta: -1.5707963267948966}
modules: [loco, us, laser, us_vir, avoid, pilo, band, sbc]
parameters:
  us_vir: {laser_rays: true}
  avoid: {virtual_matching: true, eps_oc_min: 0.10, eps_oc_max: 0.10}
script:
  - module: pilo
    request: execute
    args:
      avoidance: true
      from_robot: false             # an absolute trajectory: a start a few cm / degrees off
      start_x: 1.525                # converges onto it (relative pieces would carry the
      start_y: 7.0                  # heading error 11 m on, to the end pose)
      start_theta: -1.5707963267948966
      v_max: 0.3
      pieces:
        - {kind: 0, length: 5.0}
        - {kind: 3, angle: 1.5707963267948966}
        - {kind: 0, length: 6.0}
    timeout: 150
    expect: OK
expect:
  no_collision: true
  min_clearance: 0.05
  end_pose: {x: 7.525, y: 2.0, theta: 0.0, tolerance: 0.15, angle_tolerance: 0.1}
