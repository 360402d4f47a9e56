# The sequencer suspends on an error reply and passes it up (§4.2): SBC_PARALLELIZE finds no
# wall on the left (the block is on the right), the plan replies NO_WALL and keeps its place.
# The controller then concatenates one more action to the suspended plan and resumes it: the
# plan goes on with the action after the failed one (turn +0.5), then the appended one (-0.5).
name: sbc_suspend_resume
description: "SBC: a failed action suspends the plan; append and resume continue it"
world: worlds/sbc_block.yaml
profile: disc.yaml
start: {x: 0.0, y: 0.64, theta: 0.0}
modules: [loco, us, laser, sbc]
script:
  - module: sbc
    request: plan
    args:
      task: first
      actions:
        - kind: move
          legs: [{dtheta: 0.0, length: 0.2}]
        - {kind: parallelize, theta_min: 0.0, side: LEFT}
        - {kind: turn, dtheta: 0.5}
    timeout: 30
    expect: NO_WALL
  - module: sbc
    request: append
    args: {task: second, actions: [{kind: turn, dtheta: -0.5}]}
    expect: OK
  - {module: sbc, request: plan, args: {resume: true}, timeout: 30, expect: OK}
  - {module: sbc, request: plan, args: {resume: true}, expect: NO_PLAN}
expect:
  no_collision: true
  end_pose: {x: 0.2, y: 0.64, theta: 0.0, tolerance: 0.02, angle_tolerance: 0.02}
