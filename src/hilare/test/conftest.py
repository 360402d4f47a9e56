"""Test isolation: a private ROS domain and localhost-only discovery for this test run."""

from hilare.testing import isolate_ros_environment

isolate_ros_environment()
