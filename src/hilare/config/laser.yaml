# Laser (hilare/laser/node.py LaserConfig).
/laser:
  ros__parameters:
    period: 0.05              # [s] re-expression of the segments in the current robot frame
    profile: hilare2
    max_scan_age: 0.5         # [s]
    max_nan_fraction: 0.5     # a scan with more NaN ranges is rejected and counted
