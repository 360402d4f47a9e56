# A 12 m x 6 m room; a 0.6 m box the path planner does not know, 0.1 m beside the straight
# path's swept width (the planned line y = 3 sweeps y in [2.625, 3.375]).
name: band_room_box
description: room 12 x 6 m, unknown box (5.7, 3.475)-(6.3, 4.075) beside the planned line y = 3
frame_id: map
obstacles:
  - {name: south, type: segment, points: [[0, 0], [12, 0]]}
  - {name: east, type: segment, points: [[12, 0], [12, 6]]}
  - {name: north, type: segment, points: [[12, 6], [0, 6]]}
  - {name: west, type: segment, points: [[0, 6], [0, 0]]}
  - {name: crate, type: box, center: [6.0, 3.775], size: [0.6, 0.6], known: false}
