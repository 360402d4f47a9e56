# P4/P5 variant (c) (seed-part1-avoid.md §5): the model of the "Salle" US_VIR is given, with the
# far corridor wall shifted +0.2 m (x = 8.6 instead of 8.4), so that matching fails on it
# (h > 2 eps_s); salle_walls(far_wall_shift=0.2). Used as a map only, never as the world.
name: salle_model_far_wall_shifted
description: "the Salle with the far corridor wall at x = 8.6 (+0.2 m)"
frame_id: map
obstacles:
  - {name: room_south, type: segment, points: [[0.0, 0.0], [6.0, 0.0]], known: true}
  - {name: room_west, type: segment, points: [[0.0, 0.0], [0.0, 5.0]], known: true}
  - {name: room_north, type: segment, points: [[0.0, 5.0], [6.0, 5.0]], known: true}
  - {name: door_south, type: segment, points: [[6.0, 0.0], [6.0, 1.975]], known: true}
  - {name: door_north, type: segment, points: [[6.0, 3.025], [6.0, 9.0]], known: true}
  - {name: corridor_far, type: segment, points: [[8.6, 0.0], [8.6, 9.0]], known: true}
  - {name: corridor_end, type: segment, points: [[6.0, 0.0], [8.6, 0.0]], known: true}
