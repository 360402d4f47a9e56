# One bubble of the band (thesis §6.3): a configuration and its free radius in the band's metric.
float64 x                         # odom frame [m]
float64 y                         # [m]
float64 theta                     # [rad]
float64 radius                    # free radius in the metric (d_cc / diff-drive distance) [m]
