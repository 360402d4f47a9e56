# Synthetic room of the LMS mission (thesis fig. 4.7, table 4.1; digest §5.3, synthetic): the
# building block K below, the room walls around it, and the two robots parked in the room
# ("Hilare2-bis" and "Junior") as boxes.
name: lms_room
description: digest §5.3 synthetic LMS room; block K [-2.5, 3.2] x [-4.5, 0]
frame_id: map
obstacles:
  - {name: room, type: polyline,
     points: [[-2.5, 0.0], [-2.5, 3.5], [6.5, 3.5], [6.5, -4.5], [3.2, -4.5]]}
  - {name: block_k, type: polygon,
     points: [[-2.5, 0.0], [3.2, 0.0], [3.2, -4.5], [-2.5, -4.5]]}
  - {name: hilare2_bis, type: box, center: [-1.8, 2.6], size: [0.8, 0.6]}
  - {name: junior, type: box, center: [5.6, 2.8], size: [0.8, 0.6]}
