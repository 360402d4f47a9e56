# T3 ([K] Fig. 1.9): a box whose corner intrudes 0.125 m into the swept width of the path.
name: t3_box
description: box (4.0, -1.5)-(4.6, -0.25) across the path to (9, 0)
frame_id: map
obstacles:
  - {name: box, type: box, center: [4.3, -0.875], size: [0.6, 1.25], known: false}
