# A solid block for the SBC wall-chaining scenarios (digest §5.2 WC-1 geometry): its top side
# y = 0 from x = -2 to 4, a convex corner V1 = (4, 0), its east side x = 4 down to y = -3.2.
name: sbc_block
description: block [-2, 4] x [-3.2, 0]; top wall, convex corner at (4, 0), east wall
frame_id: map
obstacles:
  - {name: block, type: polygon, points: [[-2.0, -3.2], [4.0, -3.2], [4.0, 0.0], [-2.0, 0.0]]}
