"""Loco: locomotion — servoing the base on a reference, elementary motions, odometry."""
