# P1/P2 ([K] Figs. 2.2, 2.11): the polyline (0,0)-(6,0)-(9,3)-(13,3) with an unknown box on the
# first leg and another beside the third leg.
name: p1_polyline_box
description: unknown boxes (3,-1.5)-(3.6,-0.2) and (10,1.9)-(10.6,2.8)
frame_id: map
obstacles:
  - {name: box_first_leg, type: box, center: [3.3, -0.85], size: [0.6, 1.3], known: false}
  - {name: box_third_leg, type: box, center: [10.3, 2.35], size: [0.6, 0.9], known: false}
