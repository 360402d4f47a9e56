# A 20 m x 6 m room; a 0.6 m box the path planner does not know, its edge 0.025 m beside the
# straight path's swept width (the planned line y = 3 sweeps y in [2.625, 3.375]) and inside
# the Reeds-Shepp band's enclosing disc (radius 0.586 m): the planned band is infeasible once
# the box is seen. It is 10 m from the start, beyond the laser's 8 m.
name: band_long_room_box
description: room 20 x 6 m, unknown box (11.7, 3.4)-(12.3, 4.0) at the planned line y = 3
frame_id: map
obstacles:
  - {name: south, type: segment, points: [[0, 0], [20, 0]]}
  - {name: east, type: segment, points: [[20, 0], [20, 6]]}
  - {name: north, type: segment, points: [[20, 6], [0, 6]]}
  - {name: west, type: segment, points: [[0, 6], [0, 0]]}
  - {name: crate, type: box, center: [12.0, 3.7], size: [0.6, 0.6], known: false}
