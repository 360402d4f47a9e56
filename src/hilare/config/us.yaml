# US (hilare/us/node.py UsConfig).
/us:
  ros__parameters:
    period: 0.05              # [s]: the 50 ms poster of [K] p. 143
    profile: hilare2
    hardware_mode_service: /sim/set_sonar_mode
    segmentation: true
