# A 20 m x 6 m room; a 0.6 m box the path planner does not know, intruding 0.075 m into the
# straight path's swept width (the planned line y = 3 sweeps y in [2.625, 3.375]): following
# the planned path collides. It is 9.7 m from the start, beyond the laser's 8 m.
name: band_long_room_box
description: room 20 x 6 m, unknown box (11.7, 3.3)-(12.3, 3.9) across the swept width of y = 3
frame_id: map
obstacles:
  - {name: south, type: segment, points: [[0, 0], [20, 0]]}
  - {name: east, type: segment, points: [[20, 0], [20, 6]]}
  - {name: north, type: segment, points: [[20, 6], [0, 6]]}
  - {name: west, type: segment, points: [[0, 6], [0, 0]]}
  - {name: crate, type: box, center: [12.0, 3.6], size: [0.6, 0.6], known: false}
