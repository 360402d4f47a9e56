# T1 ([K] Fig. 1.3): a U-shaped trap opening toward the robot, goal behind it.
name: t1_u_trap
description: U (4,-1)-(4,1), (2.5,1)-(4,1), (2.5,-1)-(4,-1); goal (7, 0)
frame_id: map
obstacles:
  - {name: bottom, type: segment, points: [[4.0, -1.0], [4.0, 1.0]], known: false}
  - {name: top_arm, type: segment, points: [[2.5, 1.0], [4.0, 1.0]], known: false}
  - {name: low_arm, type: segment, points: [[2.5, -1.0], [4.0, -1.0]], known: false}
