"""The US_VIR module: virtual echoes of the known map in ``/us/echos`` format.

Every period ([K] §2.3.1: synchronised with the real measures so that real and virtual segments
can be matched for the same robot state) it reads ``/loco/position`` and writes
``/us_vir/echos`` (and, when ``laser_rays`` is on, ``/us_vir/scan``, laser-type virtual rays).
Control requests switch polygon/bitmap computation, change the sensor model and its noise,
and add or remove virtual obstacles. Without a fresh position nothing is written.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

import numpy as np
from rclpy.time import Time
from sensor_msgs.msg import LaserScan

from hilare.genom.config import ModuleConfig, param
from hilare.genom.module import GenomModule
from hilare.genom.poster import STREAM_QOS, PosterReader
from hilare.genom.reports import Report, ReportCatalog
from hilare.genom.runtime import run_node
from hilare.models.geometry import Pose2D
from hilare.models.robot import load_profile
from hilare.models.world import World
from hilare.us_vir.core import BITMAP, VirtualSensors
from hilare_msgs.msg import RobotPosition, UsEchos
from hilare_msgs.srv import UsVirObstacle, UsVirSetMode, UsVirSetSensorModel


class UsVirReports(ReportCatalog, module_number=4):
    """Reports of US_VIR (module number 4); it uses the shared ones only."""


@dataclass
class UsVirConfig(ModuleConfig):
    """Parameters of US_VIR (``config/us_vir.yaml``)."""

    period: float = param(0.05, "period [s] (that of US)", min=0.01, max=1.0, read_only=True)
    profile: str = param("hilare2", "robot profile (sensor layout)", read_only=True)
    map: str = param("empty_room", "world whose known obstacles are the map", read_only=True)
    mode: str = param("polygon", "computation: polygon or bitmap", choices=("polygon", "bitmap"),
                      read_only=True)
    resolution: float = param(0.05, "bitmap cell [m]", min=0.005, max=1.0, read_only=True)
    laser_rays: bool = param(False, "also write laser-type virtual rays to /us_vir/scan")
    max_position_age: float = param(0.2, "older positions produce nothing [s]", min=0.01,
                                    max=5.0)
    seed: int = param(0, "seed of the optional measurement noise", min=0)


class UsVirModule(GenomModule[UsVirConfig]):
    """Virtual ultrasonic (and laser-type) sensing."""

    reports = UsVirReports
    config_type = UsVirConfig

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__("us_vir", **node_kwargs)
        self.profile = load_profile(self.config.profile)
        known = World.from_yaml(self.config.map).subset(known_only=True)
        self.sensors = VirtualSensors(known, self.profile, self.config.resolution)
        if self.config.mode == "bitmap":
            self.sensors.set_mode(BITMAP)
        self.rng = np.random.default_rng(self.config.seed)
        mounts = sorted(self.profile.sonars, key=lambda s: s.index)
        self.geometry = np.array([[s.mount.x, s.mount.y, s.mount.theta] for s in mounts])
        self.position: PosterReader[RobotPosition] = self.add_reader("/loco/position",
                                                                     RobotPosition)
        self.echos_poster = self.add_poster("echos", UsEchos)
        self.scan_pub = self.create_publisher(LaserScan, "~/scan", STREAM_QOS)
        self.add_task("virtual", self.config.period, permanent=self._compute)
        self.add_control_request("set_mode", UsVirSetMode, self._set_mode)
        self.add_control_request("set_sensor_model", UsVirSetSensorModel, self._set_model)
        self.add_control_request("add_obstacle", UsVirObstacle, self._add_obstacle)
        self.add_control_request("remove_obstacle", UsVirObstacle, self._remove_obstacle)

    def _compute(self, now: float) -> None:
        robot = self.position.fresh(self.config.max_position_age, now)
        if robot is None:
            return
        pose = Pose2D(robot.x, robot.y, robot.theta)
        ranges = self.sensors.sonar_ranges(pose, self.rng)
        model = self.sensors.model
        valid = np.isfinite(ranges)
        r = np.where(valid, ranges, np.nan)
        gx, gy, gt = self.geometry.T
        msg = UsEchos()
        msg.header.frame_id = "base_link"
        msg.mode = UsEchos.SIMULT
        msg.ranges = ranges.astype(np.float32).tolist()
        msg.valid = valid.tolist()
        msg.fired = [True] * ranges.size
        msg.sensor_x = gx.astype(np.float32).tolist()
        msg.sensor_y = gy.astype(np.float32).tolist()
        msg.sensor_theta = gt.astype(np.float32).tolist()
        msg.point_x = (gx + r * np.cos(gt)).astype(np.float32).tolist()
        msg.point_y = (gy + r * np.sin(gt)).astype(np.float32).tolist()
        msg.range_min = float(model.range_min)
        msg.range_max = float(model.range_max)
        msg.cone_half_angle = float(model.cone_half_angle)
        msg.robot = robot
        stamp = Time.from_msg(robot.header.stamp, clock_type=self.get_clock().clock_type)
        self.echos_poster.write(msg, stamp=stamp)  # dated by the position it was computed at
        if self.config.laser_rays:
            spec = self.profile.laser
            scan = LaserScan()
            scan.header.stamp = robot.header.stamp
            scan.header.frame_id = spec.frame_id
            angles = spec.angles()
            scan.angle_min, scan.angle_max = float(angles[0]), float(angles[-1])
            scan.angle_increment = float(spec.angle_increment)
            scan.range_min, scan.range_max = float(spec.range_min), float(spec.range_max)
            scan.ranges = self.sensors.laser(pose, spec).astype(np.float32).tolist()
            self.scan_pub.publish(scan)

    def _set_mode(self, request: Any, response: Any) -> Report:
        problem = self.sensors.set_mode(int(request.mode), float(request.resolution))
        return _verdict(problem)

    def _set_model(self, request: Any, response: Any) -> Report:
        problem = self.sensors.set_sensor_model(
            float(request.cone_half_angle), int(request.rays_per_cone),
            float(request.range_min), float(request.range_max), float(request.noise_sigma),
            bool(request.specular), float(request.specular_critical_angle))
        return _verdict(problem)

    def _add_obstacle(self, request: Any, response: Any) -> Report:
        problem = self.sensors.add_obstacle(str(request.name), list(request.x), list(request.y),
                                            bool(request.closed))
        return _verdict(problem)

    def _remove_obstacle(self, request: Any, response: Any) -> Report:
        problem = self.sensors.remove_obstacle(str(request.name))
        return _verdict(problem)


def _verdict(problem: Optional[str]) -> Report:
    return ReportCatalog.OK if problem is None else ReportCatalog.INVALID_PARAMETER.with_message(
        problem)


def main(args: Optional[list[str]] = None) -> int:
    """``ros2 run hilare us_vir``."""
    return run_node(UsVirModule, args)

