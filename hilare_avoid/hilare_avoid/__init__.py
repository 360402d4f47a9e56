"""Avoid: rotational potential field, RtCam and RtPtCam (thesis ch. 1-2).

This package is filled by its own issue; today it holds the package skeleton only.
"""
