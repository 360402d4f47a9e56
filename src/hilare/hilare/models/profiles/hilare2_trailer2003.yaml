# Hilare2 as used in 2003 pulling a trailer [B] (Bonnafous & Lamiraux, IROS 2003): the same base
# with the speed and acceleration limits of that paper (digest seed-architecture.md §3.5).
# The trailer itself is not modelled. Everything not set here comes from hilare2.yaml.
name: hilare2_trailer2003
extends: hilare2
description: >-
  Hilare2 with the [B] 2003 limits: 0.12 m/s, 0.15 rad/s, 0.1 m/s², 0.1 rad/s²
  (set-points every 25 ms in [B]).
v_max: 0.12       # [B]
w_max: 0.15       # [B]
a_max: 0.1        # [B]
alpha_max: 0.1    # [B]
