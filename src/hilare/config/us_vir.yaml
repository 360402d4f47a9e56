# US_VIR (hilare/us_vir/node.py UsVirConfig).
/us_vir:
  ros__parameters:
    period: 0.05              # [s], that of US
    profile: hilare2
    map: empty_room           # the world whose known obstacles US_VIR is given
    mode: polygon             # polygon | bitmap (switchable with /us_vir/set_mode)
    resolution: 0.05          # [m] bitmap cell
    laser_rays: false         # also /us_vir/scan
    max_position_age: 0.2     # [s]
    seed: 0
