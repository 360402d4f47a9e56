# Synthetic world of the HVTL mission (thesis fig. 4.9; digest §5.5, synthetic): two environment
# models chained. Map 1 is the HVL world (worlds/hvl.yaml, digest §5.4), from A to B. Map 2 is
# the side corridor below B (walls x = -15.0 and x = -12.375, 2.625 m wide, down to y = -12) and
# the room it opens into (x in [-19, -8], y in [-17, -12]); its frame (the "junction frame" of
# the digest) has its origin at the corridor's mouth, MAP2_ORIGIN = (-13.6875, -7.79) in map 1,
# axes parallel to map 1's. The corridor walls end at the room's top wall: convex corners
# (-12.375, -12) and (-15, -12). Everything else is the HVL world unchanged.
name: hvtl
description: digest §5.5 synthetic HVTL world (HVL world + side corridor and room of map 2)
frame_id: map
obstacles:
  - {name: block_k, type: polygon,
     points: [[-16.0, 0.0], [3.855, 0.0], [4.186, -5.44], [-16.0, -6.685]]}
  # HVL hall, W5, W4 down to V4, then map 2: the corridor's east wall and the room
  - {name: hall_w4_and_room, type: polyline,
     points: [[-3.0, 0.0], [-3.0, 4.0], [6.2, 4.0], [6.2, -6.562], [-5.0, -7.253],
              [-12.375, -7.708], [-12.375, -12.0], [-8.0, -12.0], [-8.0, -17.0],
              [-19.0, -17.0], [-19.0, -12.0], [-15.0, -12.0]]}
  - {name: w4b, type: polyline, points: [[-15.0, -12.0], [-15.0, -7.870], [-16.0, -7.931]]}
  - {name: note2_box, type: box, center: [-4.992305, -6.131322], size: [0.3, 0.25],
     yaw_deg: -176.470673, known: false}
