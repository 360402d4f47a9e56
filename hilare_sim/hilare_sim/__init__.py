"""The simulated Hilare2: worlds, robot profiles, laser, sonar ring, kinematics.

This package is filled by its own issue; today it holds the package skeleton only.
"""
