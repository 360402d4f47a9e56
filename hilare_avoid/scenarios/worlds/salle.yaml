# P4/P5 ([K] Figs. 2.13, 2.14; seed-part1-avoid.md §5): the "Salle", as
# hilare_avoid.scenarios.salle_walls(): room [0,6]x[0,5], a 1.05 m door in the wall x = 6 at
# y in [1.975, 3.025], a corridor x in [6, 8.4] along y (thin walls).
# Every wall is known: it is also the model US_VIR is given.
name: salle
description: "room [0,6]x[0,5], 1.05 m door at x = 6, corridor x in [6, 8.4]"
frame_id: map
obstacles:
  - {name: room_south, type: segment, points: [[0.0, 0.0], [6.0, 0.0]], known: true}
  - {name: room_west, type: segment, points: [[0.0, 0.0], [0.0, 5.0]], known: true}
  - {name: room_north, type: segment, points: [[0.0, 5.0], [6.0, 5.0]], known: true}
  - {name: door_south, type: segment, points: [[6.0, 0.0], [6.0, 1.975]], known: true}
  - {name: door_north, type: segment, points: [[6.0, 3.025], [6.0, 9.0]], known: true}
  - {name: corridor_far, type: segment, points: [[8.4, 0.0], [8.4, 9.0]], known: true}
  - {name: corridor_end, type: segment, points: [[6.0, 0.0], [8.4, 0.0]], known: true}
