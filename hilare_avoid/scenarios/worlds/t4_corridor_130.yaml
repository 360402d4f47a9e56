# T4 ([K] Fig. 1.10; seed-part1-avoid.md §5): a thin-walled corridor 1.30 m wide for a 0.75 m wide
# robot, as hilare_avoid.scenarios.t4_corridor(1.30).
name: t4_corridor_130
description: corridor walls (3, +-0.650)-(6, +-0.650), goal (9, 0)
frame_id: map
obstacles:
  - {name: left_wall, type: segment, points: [[3.0, 0.650], [6.0, 0.650]], known: false}
  - {name: right_wall, type: segment, points: [[3.0, -0.650], [6.0, -0.650]], known: false}
