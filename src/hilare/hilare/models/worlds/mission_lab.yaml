# The default mission's world (issue 8): a lab in the spirit of the thesis, 25.5 m x 8 m.
#   corridor    y 0-4, x 0-12 (4 m wide, as the T5.7 corridor of [K] §5.9), opening east on
#   workshop    x 12-25.5, y 0-8 (a hall);
#   office A    x 0-6,  y 4-8: door A x 1.00-2.05 in its south wall (1.05 m, the P4 "Salle" door);
#   room B      x 6-12, y 4-8: door B x 9.00-10.30 (1.30 m, the door width of [B]).
# Walls are thin segments; furniture is solid (boxes). Known obstacles are the map US_VIR and the
# planners are given (this same file is the scenarios' `map:`). Two obstacles are NOT in it:
#   trolley     (3.2, 1.2), 0.6 x 1.2 m, in the corridor on the second leg (y = 2) of the Pilo
#               phase: it intrudes 0.175 m into the robot's swept width (as P1's box, [K] Fig. 2.2);
#   crate       (16.425, 2.6), 0.6 x 0.6 m, in the workshop on the Band phase's line y = 2: it
#               intrudes 0.075 m into the swept width (as T5.7's box) and is 8.2 m from the laser
#               at the Band phase's start (beyond its 8 m), so the initial band is feasible.
# The mission (src/hilare/missions/): Pilo+Avoid from office A through door A into the corridor
# past the trolley; Band along the corridor into the workshop past the crate; SBC round the
# workbench (west face x = 20.275, convex corner V = (20.275, 4.0), north face y = 4.0).
name: mission_lab
description: "lab: corridor, office, room, workshop; doors 1.05 and 1.30 m; trolley and crate unknown"
frame_id: map
obstacles:
  # outer walls
  - {name: south_wall, type: segment, points: [[0.0, 0.0], [25.5, 0.0]]}
  - {name: east_wall, type: segment, points: [[25.5, 0.0], [25.5, 8.0]]}
  - {name: north_wall, type: segment, points: [[25.5, 8.0], [0.0, 8.0]]}
  - {name: west_wall, type: segment, points: [[0.0, 8.0], [0.0, 0.0]]}
  # corridor north wall (the rooms' south walls): door A x 1.00-2.05, door B x 9.00-10.30
  - {name: office_a_south_west, type: segment, points: [[0.0, 4.0], [1.0, 4.0]]}
  - {name: rooms_south_mid, type: segment, points: [[2.05, 4.0], [9.0, 4.0]]}
  - {name: room_b_south_east, type: segment, points: [[10.3, 4.0], [12.0, 4.0]]}
  # office A / room B, room B / workshop
  - {name: rooms_wall, type: segment, points: [[6.0, 4.0], [6.0, 8.0]]}
  - {name: room_b_east, type: segment, points: [[12.0, 4.0], [12.0, 8.0]]}
  # furniture (known)
  - {name: shelf_a, type: box, center: [0.2, 7.35], size: [0.4, 1.1]}
  - {name: desk_a, type: box, center: [3.6, 7.625], size: [1.4, 0.65]}
  - {name: cupboard_a, type: box, center: [5.7, 5.5], size: [0.6, 1.2]}
  - {name: table_b, type: box, center: [8.0, 6.0], size: [1.2, 0.8]}
  - {name: cabinet_corridor, type: box, center: [8.2, 0.2], size: [0.8, 0.4]}
  - {name: shelf_workshop, type: box, center: [17.0, 7.7], size: [3.0, 0.6]}
  - {name: workbench, type: box, center: [22.075, 2.4], size: [3.6, 3.2]}
  # not in the map
  - {name: trolley, type: box, center: [3.2, 1.2], size: [0.6, 1.2], known: false}
  - {name: crate, type: box, center: [16.425, 2.6], size: [0.6, 0.6], known: false}
