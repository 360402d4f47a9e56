# One SBC action of any kind with its parameters (the plan vocabulary of thesis §4.3), as the
# plan request /sbc/plan and /sbc/append carry it. `kind` selects the action; only the fields
# of that kind are read. Enumerations are upper-case names (lower case is accepted).
string TURN="turn"
string MOVE="move"
string ARC="arc"
string MOVE_TO_CONTACT="move_to_contact"
string PARALLELIZE="parallelize"
string WALL_FOLLOW="wall_follow"
string FOLLOW_CORRIDOR="follow_corridor"

string kind                               # one of the constants above

# turn (SBC_TURN(Δθ)) and arc (SBC_ARC(Δθ, r, u)): heading change [rad], CCW positive
float64 dtheta
# move (SBC_MOVE(Move1, Move2...)): the legs, in order
hilare_msgs/SbcMoveLeg[] legs
# arc: radius [m] > 0; arc and move_to_contact: FORWARD or BACKWARD
float64 radius
string direction "FORWARD"

# move_to_contact (SBC_MOVE_TO_CONTACT(L_max, d_c, Δd, u), §3.3.1)
float64 max_travel                        # L_max [m] > 0
float64 contact_distance                  # d_c [m] > 0: body clearance at the end
float64 tolerance                         # Δd [m] >= 0
float64 blind_travel                      # L_blind [m] > 0; 0: min(L_max, half the range)
float64 sector_half_angle                 # half opening of Ω [rad] in (0, π/2]; 0: default

# parallelize (SBC_PARALLELIZE(θ_min, s), §3.3.2)
float64 theta_min                         # minimum rotation [rad], signed, |θ_min| <= 2π
string side                               # LEFT or RIGHT: where the wall ends up

# wall_follow (SBC_WALL_FOLLOW(walls), §3.3.3, §3.6)
hilare_msgs/SbcWall[] walls
float64 max_opening 1.0                   # [m] gaps merged along a wall (and follow_corridor)
string dw_reference "BODY"                # BODY or CENTER: what d_w is measured from
string vertex_detection "AUTO"            # AUTO, LASER or SONAR
float64 max_approach_angle                # α_m [rad] > 0; 0: the module's default

# follow_corridor (SBC_FOLLOW_CORRIDOR(L, offset), a proposal; the thesis names it only)
float64 length                            # [m] > 0 along the corridor axis
float64 offset                            # [m] from the centre line, positive to the left
float64 min_clearance 0.15                # [m] > 0 body clearance to either wall
float64 one_wall_time 3.0                 # [s] > 0 with one wall seen before NOT_A_CORRIDOR
