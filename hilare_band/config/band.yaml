# Band (thesis ch. 6-7): bubble band built from a planner path, deformed by perceived obstacles,
# executed through the execution controller and command stage; Loco tracks /band/ref.
/band:
  ros__parameters:
    period: 0.05                 # band update and command step [s]
    controller_period: 0.1       # execution controller (§7.3) [s]
    profile: hilare2
    metric: reeds_shepp          # reeds_shepp (§6.2, virtual radius) or diff_drive (§6.1)
    # diff_drive is Hilare2's own (no minimum turning radius): in the randomised sweep it
    # passes doors Reeds-Shepp refuses (hilare_sim/sweep.py, mode band_dd); the default stays
    # until the scenarios, tests and benchmarks that assume Reeds-Shepp name it.
    turning_radius: 0.4          # [m] our choice: Hilare2 follows any curvature
    influence_distance: 1.5      # d_c [m]
    contraction_gain: 0.5        # K_c (digest §6)
    repulsion_gain: 3.0          # K_r (digest: 1.0, which leaves the band BLOCKED at a box)
    heading_gain: 1.0            # K_h, heading-alignment potential (our addition)
    path_spacing: 0.05           # planner path sampling [m]
    blocked_cycles: 200          # updates below R_min before BLOCKED (10 s)
    build_cycles: 100            # band updates after creation
    updates_per_step: 10         # band updates per codel step while building
    commit_margin: 1.0           # Δ of §7.3 step 11 [s]
    v_max: 0.0                   # [m/s]; 0: the robot's
    goal_tolerance: 0.1          # [m]
    max_start_offset: 0.5        # [m]
    position_timeout: 0.2        # [s]
    sensor_brake_age: 0.3        # [s] segments of older measures: brake and wait
    sensor_timeout: 1.0          # [s] segments of older measures end the run with STALE_POSTER
    use_laser: true
    use_us: true
    use_us_vir: false            # known map through US_VIR's virtual echoes (needs us_vir)
    obstacle_memory: 1.0         # perceived obstacles kept [s]
    obstacle_period: 0.1         # band obstacles renewed at most this often [s] (0.25: BLOCKED)
    path_period: 0.5             # /band/path written this often [s]
    tracking_gains: "2.0,8.0,3.0"  # k_x, k_y, k_theta (Kanayama)
    reference_max_age: 0.3       # [s]
    halt_timeout: 3.0            # [s]
