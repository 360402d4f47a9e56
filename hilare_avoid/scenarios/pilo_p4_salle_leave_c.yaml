# P4 variant (c) (seed-part1-avoid.md §5, [K] Fig. 2.13): leaving the "Salle" through its 1.05 m
# door, model's far corridor wall shifted +0.2 m. Pilo executes (2,2.5)-(7.2,2.5)-(7.2,8)
# at 0.3 m/s, stopping and turning on the spot at the corner (as the oracle's p4_leave_salle
# stream), with avoidance: Avoid tracks /pilo/ref (RtPtCam), with simulated laser and sonar;
# US_VIR's map is the Salle with the far corridor wall at x = 8.6
# (worlds/salle_model_far_wall_shifted.yaml):
# that wall is not matched (h > 2 eps_s) and keeps d0i, the others are known (d0c = 0.25 m).
# Expected (digest): OK (GOAL) even though matching fails on that wall, no collision, axle within
# 0.15 m of the end.
# Measured: OK at t = 54.3 s, axle (7.200, 8.015), minimum clearance 0.076 m, no collision: the
# same run as (a), since the unmatched far wall (0.825 m from the body's side in the corridor)
# never comes within d0i = 0.467 m; the format cannot assert that matching failed on it.
name: pilo_p4_salle_leave_c
description: "P4 (c): leave the Salle through its 1.05 m door, model's far wall shifted +0.2 m"
world: worlds/salle.yaml
map: worlds/salle_model_far_wall_shifted.yaml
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
