# A small lab: a corridor along the south (y 0-2 m) and two rooms north of it (y 2-8 m),
# separated by a wall at x = 6 m. Room A opens on the corridor through a 1.1 m door, room B
# through a 1.3 m one (the door width of [B]). The corridor's south wall is smooth (glazed):
# sonars lose their echoes on it at grazing incidence. Box "cabinet_b" is not in the known map.
name: lab
description: two rooms, a corridor, doors of 1.1 m and 1.3 m, boxes, one smooth wall
frame_id: map
obstacles:
  # outer walls
  - {name: corridor_south, type: segment, points: [[0.0, 0.0], [12.0, 0.0]], smooth: true}
  - {name: east_wall, type: segment, points: [[12.0, 0.0], [12.0, 8.0]]}
  - {name: north_wall, type: segment, points: [[12.0, 8.0], [0.0, 8.0]]}
  - {name: west_wall, type: segment, points: [[0.0, 8.0], [0.0, 0.0]]}
  # corridor / rooms wall with two doors: room A x 2.0-3.1 (1.1 m), room B x 8.5-9.8 (1.3 m)
  - {name: corridor_north_a, type: segment, points: [[0.0, 2.0], [2.0, 2.0]]}
  - {name: corridor_north_mid, type: segment, points: [[3.1, 2.0], [8.5, 2.0]]}
  - {name: corridor_north_b, type: segment, points: [[9.8, 2.0], [12.0, 2.0]]}
  # wall between the rooms
  - {name: rooms_wall, type: segment, points: [[6.0, 2.0], [6.0, 8.0]]}
  # furniture
  - {name: table_a, type: box, center: [4.0, 5.5], size: [1.2, 0.8]}
  - {name: shelf_a, type: box, center: [0.3, 6.0], size: [0.4, 2.0]}
  - {name: cabinet_b, type: box, center: [9.0, 5.0], size: [0.6, 0.6], yaw_deg: 30, known: false}
  - name: pillar_corridor
    type: polygon
    points: [[7.2, 1.6], [7.6, 1.6], [7.6, 2.0], [7.2, 2.0]]
