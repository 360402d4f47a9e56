# The default mission (issue 8; `make demo`, `hilare mission`): one run in the shipped lab
# (src/hilare/hilare/models/worlds/mission_lab.yaml: a 4 m corridor, office A behind a 1.05 m
# door, room B behind a 1.30 m one, a workshop with a workbench; a trolley and a crate the map
# does not have) that uses every module. The phases chain: each starts where the previous one
# ends (checked on the ground truth of each phase's own span).
#   1. pilo_avoid: Pilo executes an absolute trajectory at 0.3 m/s with avoidance (Avoid tracks
#      /pilo/ref, RtPtCam; Loco tracks /avoid/ref): out of office A through door A, a quarter
#      turn, east along the corridor past the trolley (0.175 m into the swept width, as P1's box).
#      Avoid matches its laser and sonar segments against US_VIR's virtual rays of the map.
#   2. band: Band runs a planned straight path along the corridor into the workshop; the crate
#      (0.075 m into the swept width, beyond the laser's 8 m at the start) appears, the bubble
#      band deforms round it (Laser, US; the known walls also through US_VIR), Loco executes it.
#   3. sbc: SBC's sensor-based plan on the workbench: move to contact, parallelize, follow its
#      west face, switch round the convex corner to the north face, follow it, end.
# Measured on the phase files (src/hilare/missions/, tests/test_mission_phases.py): OK in each,
# clearance 0.116 / 0.633 / 0.133 m, 55 + 66 + 41 s of simulated time.
name: lab_mission
description: "the lab mission: Pilo+Avoid past a trolley, Band past a crate, SBC round a bench"
world: mission_lab
map: mission_lab
profile: hilare2
start: {x: 1.525, y: 7.0, theta: -1.5707963267948966}
modules: [loco, us, laser, us_vir, avoid, pilo, band, sbc]
parameters:
  us_vir: {laser_rays: true}
  avoid: {virtual_matching: true, eps_oc_min: 0.10, eps_oc_max: 0.10}
  band: {use_us_vir: true}
phases:
  - name: pilo_avoid
    description: "Pilo with Avoid: out of office A through its 1.05 m door, past the trolley"
    script:
      - module: pilo
        request: execute
        args:
          avoidance: true
          from_robot: false         # absolute: a start a few cm / degrees off converges onto it
          start_x: 1.525
          start_y: 7.0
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
  - name: band
    description: "Band: a planned path along the corridor into the workshop, past the crate"
    script:
      - module: band
        request: run
        args:
          path:
            header: {frame_id: odom}
            poses:
              - {pose: {position: {x: 7.525, y: 2.0}}}
              - {pose: {position: {x: 18.825, y: 2.0}}}
        timeout: 150
        expect: OK
    expect:
      no_collision: true
      min_clearance: 0.3
      end_pose: {x: 18.825, y: 2.0, theta: 0.0, tolerance: 0.15, angle_tolerance: 0.1}
  - name: sbc
    description: "SBC: contact, parallelize, follow the workbench round its corner, end"
    script:
      - module: sbc
        request: plan
        args:
          task: workbench
          actions:
            - {kind: move_to_contact, max_travel: 1.0, contact_distance: 0.25, tolerance: 0.1}
            - {kind: parallelize, theta_min: 0.6, side: RIGHT}
            - kind: wall_follow
              walls:
                - {side: RIGHT, follow_distance: 0.34, blind_length: 1.5, search_length: 1.0,
                   vertex_type: CONVEX, vertex_angle: 1.5707963, vertex_action: SWITCH_WALL}
                - {side: RIGHT, follow_distance: 0.34, blind_length: 2.5, search_length: 0.0,
                   vertex_type: NONE, vertex_action: END_FOLLOW}
        timeout: 120
        expect: OK
    expect:
      no_collision: true
      min_clearance: 0.1
      end_pose: {x: 22.775, y: 4.715, theta: 0.0, tolerance: 0.1, angle_tolerance: 0.1}
expect:
  no_collision: true
