"""Pilo, the pilot: trajectories of segments, arcs, clothoids and anticlothoids (and turns on
the spot) parameterised under Hilare2's limits into a time-indexed set-point stream f(t)
([K] §2.2.1, Fig. 2.1; Annex A, Fig. A.4).

Modules:
    :mod:`~hilare.pilo.primitives`: :class:`Line`, :class:`Arc`, :class:`Clothoid`,
        :class:`Anticlothoid`, :class:`Turn`, their exact geometry (Fresnel integrals).
    :mod:`~hilare.pilo.trajectory`: :class:`Trajectory`, poses and curvature along it,
        curvature jumps and cusps.
    :mod:`~hilare.pilo.paths`: polylines to blended trajectories, YAML/JSON lists.
    :mod:`~hilare.pilo.core`: :func:`parameterise`, :class:`TimedTrajectory`,
        :class:`SetPoint`; re-exports all of the above.
    :mod:`~hilare.pilo.node`: the ROS node (the only module importing rclpy).
"""
