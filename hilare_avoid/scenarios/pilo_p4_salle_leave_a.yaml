# P4 variant (a) (seed-part1-avoid.md §5, [K] Fig. 2.13): leaving the "Salle" through its 1.05 m
# door, all walls matched. Pilo executes (2,2.5)-(7.2,2.5)-(7.2,8) at 0.3 m/s, stopping and
# turning on the spot at the corner (as the oracle's p4_leave_salle stream), with avoidance: Avoid
# tracks /pilo/ref (RtPtCam), with simulated laser and sonar; US_VIR is given the true Salle
# (worlds/salle.yaml) and Avoid matches its segments against US_VIR's: the walls are known, d0c =
# d_p + eps_oc = 0.15 + 0.10 = 0.25 m.
# Expected (digest): OK (GOAL), no collision, axle within 0.15 m of the end.
# Measured: OK at t = 54.3 s, axle (7.200, 8.015), minimum clearance 0.076 m (at the door; the
# prototype's was 1-61 mm), no collision.
name: pilo_p4_salle_leave_a
description: "P4 (a): leave the Salle through its 1.05 m door, all walls matched"
world: worlds/salle.yaml
map: worlds/salle.yaml
profile: hilare2
start: {x: 2.0, y: 2.5, theta: 0.0}
modules: [loco, us, laser, us_vir, avoid, pilo]
parameters:
  us_vir: {laser_rays: true}
  avoid: {virtual_matching: true, eps_oc_min: 0.10, eps_oc_max: 0.10}
script:
  - module: pilo
    request: execute
    args:
      avoidance: true
      from_robot: true
      v_max: 0.3
      pieces:
        - {kind: 0, length: 5.2}
        - {kind: 3, angle: 1.5707963267948966}
        - {kind: 0, length: 5.5}
    timeout: 150
    expect: OK
expect:
  no_collision: true
  end_pose: {x: 7.2, y: 8.0, tolerance: 0.15}
