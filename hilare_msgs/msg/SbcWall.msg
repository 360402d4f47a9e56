# One wall of SBC_WALL_FOLLOW: SBC_ONE_WALL(s, d_w, L1, L2, SBC_VERTEX(type, Δθ, action))
# (thesis §4.3, figs. 4.4-4.5). Enumerations are upper-case names (lower case is accepted).
string side                               # LEFT or RIGHT
float64 follow_distance                   # d_w [m] > 0 (body clearance; see dw_reference)
float64 blind_length                      # L1 [m] >= 0: the vertex cannot be seen before it
float64 search_length                     # L2 [m] >= 0: the vertex lies in [L1, L1 + L2]
string vertex_type "NONE"                 # CONVEX, CONCAVE or NONE
float64 vertex_angle                      # Δθ [rad] in [0, π): angle to the next wall
string vertex_action "END_FOLLOW"         # END_FOLLOW (last wall), SWITCH_WALL or SWITCH_SIDE
