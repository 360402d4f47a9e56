"""Band: elastic band, nonholonomic bubble band, Bézier execution (thesis ch. 5-7).

Pure algorithm code (numpy, shapely; no rclpy). The ROS node (``node.py``) wraps it.

Modules:
    :mod:`~hilare_band.obstacles`: obstacle segments (world map, laser segments, sonar points,
        solid outlines), vectorised clearance of a disc or of the robot's footprint with the
        gradient ``J_xᵀ ∂d/∂x``, obstacle growth, chord/wall crossing.
    :mod:`~hilare_band.reeds_shepp`: the Reeds–Shepp metric (§6.2), vectorised: ``d_cc`` and the
        shortest paths (44 candidate words), interpolation, elementary pieces; ``d_cp`` by the
        closed forms of Tables 6.1/6.2; ``d_cs`` by an exact candidate search, with gradients.
    :mod:`~hilare_band.metrics`: bubble metrics — :class:`~hilare_band.metrics.DiffDriveMetric`
        (rotate–translate–rotate for Hilare2's zero turning radius, §6.1 adapted) and
        :class:`~hilare_band.metrics.ReedsSheppMetric` (car-like, §6.2).
    :mod:`~hilare_band.pieces`: elementary path pieces (segments, arcs, turns on the spot).
    :mod:`~hilare_band.dynamics`: the damped displacement law (5.4) and its Annex C.2 step
        bounds.
    :mod:`~hilare_band.elastic_band`: the elastic band of chapter 5 (contraction, repulsion,
        MDT bending torque with dead zone, insertion/deletion, states, heavy goal).
    :mod:`~hilare_band.bubble_band`: the bubble band of chapter 6 (creation from a planner
        path, connection/contraction/repulsion potentials with hysteresis, R_min, loops).
    :mod:`~hilare_band.bezier`: Bézier curves and the 4-/6-point arc approximations (§7.1).
    :mod:`~hilare_band.timing`: time parameterisation — cubic, 2-spline, 3-spline — under
        speed and acceleration limits (§7.2).
    :mod:`~hilare_band.execution`: path timing, the execution controller that fixes parts of
        the band with their zero-final-speed continuations, and the command stage (§7.3).

Every value the thesis does not give (gains, margins, radii, limits) is a named default with its
source (the digest ``seed-part3-band.md`` §6 set-up, or marked "our choice").
"""
