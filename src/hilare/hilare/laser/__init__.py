"""Laser: 2D scan acquisition and segmentation ([K] annex B.3, §1.7.2)."""
