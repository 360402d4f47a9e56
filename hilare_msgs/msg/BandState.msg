# Poster /band/state: the bubble band (thesis ch. 6) and its execution (§7.3) this cycle.
std_msgs/Header header            # frame_id: "odom"
string request                    # running request ("build", "run") or empty
string state                      # INITIAL / OPTIMIZING / CONVERGED / DEFORMING / BLOCKED /
                                  # NO_FEASIBLE_BAND, or NONE when no band exists
string controller_state           # execution controller (§7.3): COMMITTED, WAITING, ... or ""
string metric                     # diff_drive or reeds_shepp
hilare_msgs/BandBubble[] bubbles  # centres and radii, start first
float64 length                    # band length in its metric [m]
float64 min_radius                # smallest bubble radius [m] (inf when no band)
uint32 obstacle_segments          # obstacles the band is deformed against
uint32 obstacle_points
uint32 commits                    # parts of the band fixed for execution so far
uint64 rejected_measures          # NaN/inf segments and points dropped since start
