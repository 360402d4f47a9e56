"""Band: the elastic band, the nonholonomic bubble band and Bezier execution of Khatib's thesis, ch. 5-7.

This package is filled by its own issue; today it holds the package skeleton only.
"""
