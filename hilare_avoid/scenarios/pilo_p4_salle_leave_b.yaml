# P4 variant (b) (seed-part1-avoid.md §5, [K] Fig. 2.13): leaving the "Salle" through its 1.05 m
# door, nothing matched, no adaptation. Pilo executes (2,2.5)-(7.2,2.5)-(7.2,8) at 0.3 m/s,
# stopping and turning on the spot at the corner (as the oracle's p4_leave_salle stream), with
# avoidance: Avoid tracks /pilo/ref (RtPtCam), with simulated laser and sonar; no US_VIR and no
# matching: every wall is unknown and repels within d0i (0.467 m).
# Expected (digest): LOCAL_MINIMUM at the door (why adaptation is needed), no collision.
# Measured: LOCAL_MINIMUM (from Avoid) at t = 28.9 s, axle (5.529, 2.610), heading 0.58 rad, in
# front of the door; minimum clearance 0.148 m, no collision.
name: pilo_p4_salle_leave_b
description: "P4 (b): leave the Salle through its 1.05 m door, nothing matched, no adaptation"
world: worlds/salle.yaml
profile: hilare2
start: {x: 2.0, y: 2.5, theta: 0.0}
modules: [loco, us, laser, avoid, pilo]
parameters:
  avoid: {virtual_matching: false, eps_oc_min: 0.10, eps_oc_max: 0.10}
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
    expect: LOCAL_MINIMUM
expect:
  no_collision: true
