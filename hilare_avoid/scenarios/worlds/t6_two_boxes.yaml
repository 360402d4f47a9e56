# T6 ([K] Fig. 1.16): two boxes with a 1.8 m gap offset from the path to (9, 0).
name: t6_two_boxes
description: boxes (4,-2)-(4.6,-0.2) and (4,1.6)-(4.6,3.1), goal (9, 0)
frame_id: map
obstacles:
  - {name: box_low, type: box, center: [4.3, -1.1], size: [0.6, 1.8], known: false}
  - {name: box_high, type: box, center: [4.3, 2.35], size: [0.6, 1.5], known: false}
