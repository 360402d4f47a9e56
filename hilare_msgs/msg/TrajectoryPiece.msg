# One primitive of a Pilo trajectory (thesis §2.2.1: segments, arcs, clothoids, anticlothoids;
# plus a turn on the spot, since Hilare2 has a zero turning radius).
uint8 LINE = 0                    # straight segment of `length`
uint8 ARC = 1                     # circular arc of `radius`, signed `angle` (left positive)
uint8 CLOTHOID = 2                # curvature linear in s, from curvature_start to curvature_end
uint8 TURN = 3                    # rotation on the spot by signed `angle`
uint8 kind
float64 length                    # LINE, CLOTHOID [m] > 0
float64 radius                    # ARC [m] > 0
float64 angle                     # ARC, TURN [rad]
float64 curvature_start           # CLOTHOID [1/m]
float64 curvature_end             # CLOTHOID [1/m]
bool reverse                      # driven backwards (a cusp separates it from a forward piece)
