"""Visualisation of runs: ``hilare plot`` (matplotlib, offline on a recording) and the Foxglove
marker node ``hilare.viz.node`` (``/viz/world``, ``/viz/robot``).

The map-frame geometry (:mod:`hilare.viz.scene`) and the marker builders
(:mod:`hilare.viz.markers`) are pure: numpy and shapely, no rclpy, no matplotlib.
"""
