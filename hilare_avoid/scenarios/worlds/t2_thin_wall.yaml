# T2 (seed-part1-avoid.md §5, [K] Fig. 1.4): a thin wall beside the straight line to the goal,
# 0.40 m from the body's side (inside d0 = 0.8 m). Nothing is in the known map.
name: t2_thin_wall
description: thin wall (4, 0.775)-(5.5, 0.775) beside the path to (9, 0)
frame_id: map
obstacles:
  - {name: thin_wall, type: segment, points: [[4.0, 0.775], [5.5, 0.775]], known: false}
