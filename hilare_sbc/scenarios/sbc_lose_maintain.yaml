# SBC_LOSE_OBSTACLES then SBC_MAINTAIN_POSITION (thesis §3.4; digest §3.5 proposals), as plan
# actions through ROS. The robot starts facing the block's top wall 0.08 m from it ("in
# collision" for a planner with a grown robot); lose_obstacles backs it out to 0.3 m of
# clearance, then maintain_position holds its control point there until the controller
# abandons the plan (the action has no natural end): ABORTED, the robot at rest.
name: sbc_lose_maintain
description: "SBC: lose obstacles to 0.3 m of clearance, then hold the position until abandoned"
world: worlds/sbc_block.yaml
profile: disc.yaml
start: {x: 0.0, y: 0.38, theta: -1.5707963}
modules: [loco, us, laser, sbc]
script:
  - module: sbc
    request: plan
    id: leave
    wait: false
    args:
      actions:
        - {kind: lose_obstacles, min_clearance: 0.3, max_travel: 0.5}
        - {kind: maintain_position, tolerance: 0.05, max_travel: 0.5}
  - {sleep: 8.0}
  - {module: sbc, request: abandon, expect: OK}
  - {join: leave, timeout: 10, expect: ABORTED}
expect:
  no_collision: true
  # 0.3 m of clearance plus the braking from the 0.15 m/s cruise (≈ 0.04 m)
  end_pose: {x: 0.0, y: 0.65, theta: -1.5707963, tolerance: 0.06, angle_tolerance: 0.05}
