"""The simulated Hilare2: worlds, robot profiles, laser and 32-sonar ring, diff-drive kinematics.

This package is filled by its own issue; today it holds the package skeleton only.
"""
