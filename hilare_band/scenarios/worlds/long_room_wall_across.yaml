# A 20 m x 6 m room cut in two by a wall the path planner does not know, 9.7 m from the start
# (beyond the laser's 8 m): no band can pass.
name: band_long_room_wall_across
description: room 20 x 6 m, unknown wall x = 11.7 from y = 0 to y = 6
frame_id: map
obstacles:
  - {name: south, type: segment, points: [[0, 0], [20, 0]]}
  - {name: east, type: segment, points: [[20, 0], [20, 6]]}
  - {name: north, type: segment, points: [[20, 6], [0, 6]]}
  - {name: west, type: segment, points: [[0, 6], [0, 0]]}
  - {name: partition, type: segment, points: [[11.7, 0], [11.7, 6]], known: false}
