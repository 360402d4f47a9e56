"""Hilare2 functional layer on ROS 2: the GenoM-on-ROS 2 framework and the base modules."""

__version__ = "0.1.0"
