# P3 (seed-part1-avoid.md §5, [K] Fig. 2.12), with adaptation: Pilo executes the line
# (0,0)-(5,0) at 0.3 m/s with avoidance, ending 0.3 m (control point) from the known wall
# x = 5.6; US_VIR is given the wall (the map) and Avoid matches its laser and sonar segments
# against US_VIR's virtual ones, so the wall is known and repels within d0c = d_p + eps_oc
# only. Avoid's parameters have no eps_oc(s) profile (AvoidParams.eps_oc_profile is not a node
# parameter, and eps_oc_rate is 0): eps_oc stays at eps_oc_min = 0.05, the end value of the
# oracle test's profile (0.15 -> 0.05), so d0c = 0.20 m all along.
# Asserted (digest): OK, stopping within 0.15 m of the end (axle x = 5), no collision.
# Measured: OK at t = 28.7 s, axle (5.017, 0.000), 0.017 m past the end, minimum clearance
# 0.133 m, no collision.
name: pilo_p3_docking_adapted
description: "P3: docking 0.3 m from a known wall, matched (d0c = 0.20 m)"
world: worlds/p3_docking_wall.yaml
map: worlds/p3_docking_wall.yaml
profile: hilare2
start: {x: 0.0, y: 0.0, theta: 0.0}
modules: [loco, us, laser, us_vir, avoid, pilo]
parameters:
  us_vir: {laser_rays: true}
  avoid: {virtual_matching: true, eps_oc_min: 0.05, eps_oc_max: 0.05}
script:
  - module: pilo
    request: execute
    args: {avoidance: true, from_robot: true, v_max: 0.3, pieces: [{kind: 0, length: 5.0}]}
    timeout: 80
    expect: OK
expect:
  no_collision: true
  end_pose: {x: 5.0, y: 0.0, tolerance: 0.15}
