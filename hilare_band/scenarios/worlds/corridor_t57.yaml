# T5.7 (seed-part3-band.md §6, [K] Figs. 5.8-5.9): a 15 m x 4 m corridor with two known
# partitions (one from each wall, on the map US_VIR is given) and a 0.6 m box the planner did
# not know, on the planned line after the first partition.
name: corridor_t57
description: corridor 15 x 4 m, partitions (4,0)-(4,0.8) and (12,4)-(12,3.2), unknown box at (10.4,2.6)
frame_id: map
obstacles:
  - {name: south, type: segment, points: [[0, 0], [15, 0]]}
  - {name: east, type: segment, points: [[15, 0], [15, 4]]}
  - {name: north, type: segment, points: [[15, 4], [0, 4]]}
  - {name: west, type: segment, points: [[0, 4], [0, 0]]}
  - {name: partition_south, type: segment, points: [[4, 0], [4, 0.8]]}
  - {name: partition_north, type: segment, points: [[12, 4], [12, 3.2]]}
  - {name: box, type: box, center: [10.4, 2.6], size: [0.6, 0.6], known: false}
