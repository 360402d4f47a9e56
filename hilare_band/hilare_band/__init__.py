"""Band: elastic band, nonholonomic bubble band, Bezier execution (thesis ch. 5-7).

This package is filled by its own issue; today it holds the package skeleton only.
"""
