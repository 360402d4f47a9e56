# T4 ([K] Fig. 1.10): a thin-walled corridor 1.15 m wide for a 0.75 m wide robot; the
# classical potential's influence zones overlap and block it, the rotational ones shrink.
name: t4_corridor_115
description: corridor walls (3, +-0.575)-(6, +-0.575), goal (9, 0)
frame_id: map
obstacles:
  - {name: left_wall, type: segment, points: [[3.0, 0.575], [6.0, 0.575]], known: false}
  - {name: right_wall, type: segment, points: [[3.0, -0.575], [6.0, -0.575]], known: false}
