# T5 limit case ([K] Fig. 1.15): the box of T3/T5 with y_top = -0.05, a face almost centred on
# the path to (9, 0).
name: t5_box_limit
description: box (4.0, -1.5)-(4.6, -0.05) across the path to (9, 0)
frame_id: map
obstacles:
  - {name: box, type: box, center: [4.3, -0.775], size: [0.6, 1.45], known: false}
