# A 6 m × 5 m room, four rough walls, one box that is not in the known map (US_VIR and the
# planners do not know it; the simulated sensors see it). Origin at the south-west corner.
name: empty_room
description: 6 m x 5 m room with one unknown box
frame_id: map
obstacles:
  - {name: south_wall, type: segment, points: [[0.0, 0.0], [6.0, 0.0]]}
  - {name: east_wall, type: segment, points: [[6.0, 0.0], [6.0, 5.0]]}
  - {name: north_wall, type: segment, points: [[6.0, 5.0], [0.0, 5.0]]}
  - {name: west_wall, type: segment, points: [[0.0, 5.0], [0.0, 0.0]]}
  - name: unknown_box
    type: box
    center: [4.2, 2.5]
    size: [0.6, 0.6]
    known: false
