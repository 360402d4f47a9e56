# One leg Move_i(Δθ, ΔL) of SBC_MOVE (thesis §4.3, fig. 4.3): rotate on the spot, then straight.
float64 dtheta                    # [rad], counter-clockwise positive
float64 length                    # [m], negative: backward
