# P3 ([K] Fig. 2.12; seed-part1-avoid.md §5): a known wall x = 5.6, y in [-2, 2], at the end of
# the straight trajectory (0,0)-(5,0): the axle ends at x = 5, the control point (l_c = 0.3 m)
# 0.3 m from the wall, the bumper d_p = 0.15 m short of it; as hilare_avoid.scenarios.p3_docking().
name: p3_docking_wall
description: known docking wall (5.6,-2)-(5.6,2)
frame_id: map
obstacles:
  - {name: dock, type: segment, points: [[5.6, -2.0], [5.6, 2.0]], known: true}
