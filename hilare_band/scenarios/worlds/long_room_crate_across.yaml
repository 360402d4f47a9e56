# A 20 m x 6 m room; a 0.6 m box the path planner does not know, across the
# planned line y = 3 (it spans y in [2.95, 3.55]): following
# the planned path collides. It is 9.7 m from the start, beyond the laser's 8 m.
name: band_long_room_crate_across
description: room 20 x 6 m, unknown box (11.7, 2.95)-(12.3, 3.55) across the line y = 3
frame_id: map
obstacles:
  - {name: south, type: segment, points: [[0, 0], [20, 0]]}
  - {name: east, type: segment, points: [[20, 0], [20, 6]]}
  - {name: north, type: segment, points: [[20, 6], [0, 6]]}
  - {name: west, type: segment, points: [[0, 6], [0, 0]]}
  - {name: crate, type: box, center: [12.0, 3.25], size: [0.6, 0.6], known: false}
