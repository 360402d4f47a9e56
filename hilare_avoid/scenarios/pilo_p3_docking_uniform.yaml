# P3 (seed-part1-avoid.md §5, [K] Fig. 2.12), without adaptation: the same docking run as
# pilo_p3_docking_adapted.yaml with no matching (no US_VIR), so the wall counts as unknown and
# repels within d0i = 1/2 a_max T_s^2 + eps_oi everywhere. Expected (digest): the robot cannot
# get close: LOCAL_MINIMUM (the oracle run: LOCAL_MINIMUM 0.22 m short of the end), no
# collision. The format cannot assert "more than 0.2 m from the end"; the report is asserted.
# Measured: LOCAL_MINIMUM (from Avoid) at t = 32.1 s, axle (4.780, -0.006), 0.22 m short of
# the end, minimum clearance 0.289 m, no collision.
name: pilo_p3_docking_uniform
description: "P3: docking 0.3 m from a wall, unmatched (uniform d0i): cannot dock"
world: worlds/p3_docking_wall.yaml
profile: hilare2
start: {x: 0.0, y: 0.0, theta: 0.0}
modules: [loco, us, laser, avoid, pilo]
script:
  - module: pilo
    request: execute
    args: {avoidance: true, from_robot: true, v_max: 0.3, pieces: [{kind: 0, length: 5.0}]}
    timeout: 80
    expect: LOCAL_MINIMUM
expect:
  no_collision: true
