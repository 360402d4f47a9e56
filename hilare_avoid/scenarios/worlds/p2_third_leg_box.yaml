# P2 ([K] Fig. 2.11; seed-part1-avoid.md §5): the P1 polyline (0,0)-(6,0)-(9,3)-(13,3) with an
# unknown box beside its third leg only, as hilare_avoid.scenarios.p2_box_third_leg().
name: p2_third_leg_box
description: unknown box (10,1.9)-(10.6,2.8) beside the third leg
frame_id: map
obstacles:
  - {name: box_third_leg, type: box, center: [10.3, 2.35], size: [0.6, 0.9], known: false}
