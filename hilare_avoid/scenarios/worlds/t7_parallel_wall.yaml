# T7 ([K] Fig. 1.17): a long wall parallel to the path, 0.45 m from the body's side.
name: t7_parallel_wall
description: wall (-1, 0.825)-(12, 0.825), goal (10, 0)
frame_id: map
obstacles:
  - {name: wall, type: segment, points: [[-1.0, 0.825], [12.0, 0.825]], known: false}
