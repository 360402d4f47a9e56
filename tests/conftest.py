"""Test isolation for the cross-package tests: a private ROS domain, localhost-only discovery."""

from hilare.testing import isolate_ros_environment

isolate_ros_environment()
