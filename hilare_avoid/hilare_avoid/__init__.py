"""Avoid: the rotational potential field (RtCam goal reaching, RtPtCam path tracking) of Khatib's thesis, ch. 1-2.

This package is filled by its own issue; today it holds the package skeleton only.
"""
