"""SBC: sensor-based actions and plans of them, task potentials (thesis ch. 3-4).

This package is filled by its own issue; today it holds the package skeleton only.
"""
