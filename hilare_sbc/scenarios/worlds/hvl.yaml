# Synthetic world of the HVL mission (thesis fig. 4.8, tables 4.2-4.3; digest §5.4, synthetic):
# building block K (W1 its top side, W2 its right side, W3 its bottom side), the top hall, the
# right passage W5, the bottom corridor wall W4 parallel to W3 and 1.244 m below it, with its
# convex end V4 = (-12.375, -7.708), the side corridor below, and the unmodelled "Note2" box
# (0.3 x 0.25) stuck on W3 at x = -5, 0.25 m into the corridor.
name: hvl
description: digest §5.4 synthetic HVL world (block K, corridor W3/W4, Note2 box)
frame_id: map
obstacles:
  - {name: block_k, type: polygon,
     points: [[-16.0, 0.0], [3.855, 0.0], [4.186, -5.44], [-16.0, -6.685]]}
  - {name: hall_and_w4, type: polyline,
     points: [[-3.0, 0.0], [-3.0, 4.0], [6.2, 4.0], [6.2, -6.562], [-5.0, -7.253],
              [-12.375, -7.708], [-12.375, -12.0]]}
  - {name: w4b, type: polyline, points: [[-15.0, -12.0], [-15.0, -7.870], [-16.0, -7.931]]}
  - {name: note2_box, type: box, center: [-4.992305, -6.131322], size: [0.3, 0.25],
     yaw_deg: -176.470673, known: false}
