"""Seeded random worlds for the randomised sweep (issue 8), without ROS.

:func:`generate` draws, from one seed (a ``numpy.random.Generator``, so the same seed gives the
same world), a rectangular room of thin walls, optionally a wall across it with a door
(1.05-1.30 m: wider than the robot's 0.75 m), a few boxes, some of them unknown to the map,
a start pose and a goal, and a *planned path* to the goal that avoids the known obstacles:

* the straight line when the robot's footprint swept along it clears every known obstacle;
* through the door (a point 1.2-1.6 m before it and one as far after it, on its axis) when the
  wall is in the way;
* else through one waypoint of a 0.25 m grid (the shortest such path that is clear).

The planned polyline is checked with shapely: the footprint placed along every leg (heading
along the leg) keeps ``PATH_CLEARANCE`` from the known obstacles, turning on the spot at every
corner keeps ``CORNER_CLEARANCE``, and Pilo's own corner-blended trajectory of the polyline
(:func:`hilare.pilo.paths.trajectory_from_poses`, the one Pilo executes) keeps
``PATH_CLEARANCE`` too. The start and the goal keep ``SweepConfig.end_clearance`` (at least
``END_CLEARANCE``) from *every* obstacle whatever the robot's heading, so a goal is never
inside furniture.

Unknown boxes are then placed near the planned path (what Avoid and Band are for: the centre
0.2-1.0 m to one side of it, so that a box usually intrudes into the swept width without
sitting dead ahead) or anywhere in the room; they may make the goal unreachable (a legitimate
LOCAL_MINIMUM or BLOCKED), never overlap the start or the goal. A draw that cannot satisfy all
this is redrawn from the same generator, so the world stays a function of the seed.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional, Union

import numpy as np
import shapely
import yaml
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry

from hilare.models.robot import RobotProfile, load_profile
from hilare.models.world import World
from hilare.pilo.paths import trajectory_from_poses

DOOR_WIDTH = (1.05, 1.30)
"""[m] the door's width range (the robot is 0.75 m wide)."""
PATH_CLEARANCE = 0.12
"""[m] footprint-to-known-obstacle distance along the planned path (a 1.05 m door leaves
0.15 m each side of a centred robot)."""
CORNER_CLEARANCE = 0.20
"""[m] ... while turning on the spot at a corner of the planned path."""
END_CLEARANCE = 0.40
"""[m] the least ``SweepConfig.end_clearance``: footprint (any heading) to any obstacle, known
or not, at the start and the goal."""
SAMPLE_STEP = 0.05
"""[m] spacing of the footprint samples along the path; [rad] of the turns' samples / 2."""
MAX_ATTEMPTS = 200


@dataclass(frozen=True)
class SweepConfig:
    """Ranges the generator draws from ([m] unless said)."""

    room_width: tuple[float, float] = (7.0, 11.0)
    room_height: tuple[float, float] = (4.5, 7.0)
    door_probability: float = 0.5
    door_width: tuple[float, float] = DOOR_WIDTH
    door_offset: tuple[float, ...] = (1.2, 1.6)   # approach points before / after the door
    known_boxes: tuple[int, int] = (0, 2)         # inclusive counts
    unknown_boxes: tuple[int, int] = (1, 2)
    box_size: tuple[float, float] = (0.3, 0.9)
    on_path_probability: float = 0.7              # an unknown box placed near the path
    on_path_offset: tuple[float, float] = (0.2, 1.0)  # its centre this far aside [m]
    on_path_position: tuple[float, float] = (0.3, 0.8)  # ... at this fraction of the path
    end_clearance: float = 0.6                    # [m] at the start and the goal (>= 0.4):
    # 0.6 puts the axle 1.19 m from every obstacle, beyond the 0.586 + 0.566 m Band's
    # Reeds-Shepp bubbles need, so that Band does not refuse the start itself
    known_on_line_probability: float = 0.5        # a known box across the start-goal line
    goal_distance: tuple[float, float] = (4.0, 9.0)
    wall_margin: float = 0.1                      # boxes keep this from the walls
    profile: str = "hilare2"


FULL = SweepConfig()
SHORT = SweepConfig(room_width=(5.5, 6.5), room_height=(4.0, 4.6), door_probability=0.5,
                    known_boxes=(0, 1), unknown_boxes=(1, 1), goal_distance=(2.5, 3.8),
                    door_offset=(1.1, 1.3))
"""Small rooms and short goals (about 3 m), for `make test`."""
PRESETS = {"full": FULL, "short": SHORT}


@dataclass(frozen=True)
class Box:
    """A box obstacle (centre, size along its axes, yaw) known to the map or not."""

    name: str
    center: tuple[float, float]
    size: tuple[float, float]
    yaw: float
    known: bool

    def polygon(self) -> Polygon:
        """The box as a shapely polygon."""
        cx, cy = self.center
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        hx, hy = self.size[0] / 2.0, self.size[1] / 2.0
        return Polygon([(cx + c * x - s * y, cy + s * x + c * y)
                        for x, y in ((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy))])


@dataclass(frozen=True)
class Door:
    """A door in the wall ``x = x``: the opening is ``y`` ± ``width``/2."""

    x: float
    y: float
    width: float


@dataclass(frozen=True)
class SweepWorld:
    """One generated world, its start, goal and planned path (map frame = odom at the start)."""

    seed: int
    preset: str
    width: float
    height: float
    walls: tuple[tuple[str, tuple[float, float], tuple[float, float]], ...]
    door: Optional[Door]
    boxes: tuple[Box, ...]
    start: tuple[float, float, float]
    goal: tuple[float, float]
    path: tuple[tuple[float, float], ...]
    plan: str
    """How the path was planned: ``straight``, ``door``, ``waypoint`` or ``door+waypoint``."""
    attempts: int = 1
    extras: dict[str, Any] = field(default_factory=dict, compare=False)

    @property
    def name(self) -> str:
        """``sweep_<preset>_<seed>``."""
        return f"sweep_{self.preset}_{self.seed}"

    @property
    def path_length(self) -> float:
        """Length of the planned polyline [m]."""
        pts = np.asarray(self.path)
        return float(np.hypot(*np.diff(pts, axis=0).T).sum())

    def world_dict(self) -> dict[str, Any]:
        """The world file's content (format of :mod:`hilare.models.world`)."""
        obstacles: list[dict[str, Any]] = [
            {"name": name, "type": "segment", "points": [list(a), list(b)]}
            for name, a, b in self.walls]
        obstacles += [{"name": b.name, "type": "box", "center": list(b.center),
                       "size": list(b.size), "yaw_deg": math.degrees(b.yaw), "known": b.known}
                      for b in self.boxes]
        door = (f", door {self.door.width:.2f} m at ({self.door.x:.2f}, {self.door.y:.2f})"
                if self.door else "")
        return {"name": self.name,
                "description": (f"seed {self.seed}: room {self.width:.2f} x {self.height:.2f} m"
                                f"{door}, {len(self.boxes)} box(es) "
                                f"({sum(not b.known for b in self.boxes)} unknown)"),
                "frame_id": "map", "obstacles": obstacles}

    def world(self, known_only: bool = False) -> World:
        """The world (or its known part)."""
        world = World.from_dict(self.world_dict())
        return world.subset(True) if known_only else world

    def write(self, path: Union[str, Path]) -> Path:
        """Write the world file; returns its path."""
        out = Path(path)
        out.write_text(yaml.safe_dump(self.world_dict(), sort_keys=False))
        return out

    def summary(self) -> dict[str, Any]:
        """A JSON-friendly description."""
        return {"seed": self.seed, "preset": self.preset, "width": self.width,
                "height": self.height,
                "door": None if self.door is None else {"x": self.door.x, "y": self.door.y,
                                                        "width": self.door.width},
                "boxes": [{"name": b.name, "center": list(b.center), "size": list(b.size),
                           "yaw": b.yaw, "known": b.known} for b in self.boxes],
                "start": list(self.start), "goal": list(self.goal),
                "path": [list(p) for p in self.path], "plan": self.plan,
                "path_length": self.path_length, "attempts": self.attempts}


# -- footprint checks --------------------------------------------------------------------------


def footprints(profile: RobotProfile, poses: np.ndarray) -> np.ndarray:
    """Shapely footprint polygons at poses (n, 3)."""
    poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    fp = profile.footprint
    c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
    xs = poses[:, 0:1] + c * fp[None, :, 0] - s * fp[None, :, 1]
    ys = poses[:, 1:2] + s * fp[None, :, 0] + c * fp[None, :, 1]
    return np.asarray(shapely.polygons(np.stack([xs, ys], axis=-1)))


def min_distance(profile: RobotProfile, poses: np.ndarray,
                 obstacles: Optional[BaseGeometry]) -> float:
    """Smallest footprint-to-obstacles distance over the poses [m]; inf without obstacles."""
    if obstacles is None or obstacles.is_empty or len(poses) == 0:
        return math.inf
    return float(np.min(shapely.distance(footprints(profile, poses), obstacles)))


def polyline_poses(points: np.ndarray, step: float = SAMPLE_STEP) -> np.ndarray:
    """Poses along the legs of a polyline, heading along each leg (n, 3)."""
    out = []
    for a, b in itertools.pairwise(points):
        length = float(np.hypot(*(b - a)))
        n = max(2, math.ceil(length / step) + 1)
        u = np.linspace(0.0, 1.0, n)[:, None]
        xy = a + u * (b - a)
        out.append(np.column_stack([xy, np.full(n, math.atan2(b[1] - a[1], b[0] - a[0]))]))
    return np.concatenate(out)


def corner_poses(points: np.ndarray, step: float = 2 * SAMPLE_STEP) -> np.ndarray:
    """Poses turning on the spot at each interior vertex, from the incoming heading to the
    outgoing one (n, 3)."""
    out = [np.empty((0, 3))]
    for i in range(1, len(points) - 1):
        h0 = math.atan2(*(points[i] - points[i - 1])[::-1])
        h1 = math.atan2(*(points[i + 1] - points[i])[::-1])
        turn = math.remainder(h1 - h0, math.tau)
        n = max(2, math.ceil(abs(turn) / step) + 1)
        heads = h0 + np.linspace(0.0, turn, n)
        out.append(np.column_stack([np.full(n, points[i][0]), np.full(n, points[i][1]), heads]))
    return np.concatenate(out)


def blended_poses(points: np.ndarray, step: float = SAMPLE_STEP) -> np.ndarray:
    """Poses along Pilo's corner-blended trajectory of the polyline (n, 3)."""
    trajectory = trajectory_from_poses(points)
    n = max(2, math.ceil(trajectory.length / step) + 1)
    return trajectory.poses_at(np.linspace(0.0, trajectory.length, n))


def path_clearances(profile: RobotProfile, points: Any, obstacles: Optional[BaseGeometry]
                    ) -> dict[str, float]:
    """Footprint clearance of a planned polyline: ``legs``, ``corners`` and ``blended``."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    return {"legs": min_distance(profile, polyline_poses(pts), obstacles),
            "corners": min_distance(profile, corner_poses(pts), obstacles),
            "blended": min_distance(profile, blended_poses(pts), obstacles)}


def path_is_clear(profile: RobotProfile, points: Any, obstacles: Optional[BaseGeometry]
                  ) -> bool:
    """True when the polyline keeps the clearances of the module docstring."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if obstacles is None or obstacles.is_empty:
        return True
    # cheap prefilter: the line itself widened by half the robot's width
    half_width = float(np.min(np.abs(profile.footprint[:, 1])))
    if LineString(pts).distance(obstacles) < half_width + PATH_CLEARANCE - 1e-9:
        return False
    if min_distance(profile, polyline_poses(pts), obstacles) < PATH_CLEARANCE:
        return False
    if min_distance(profile, corner_poses(pts), obstacles) < CORNER_CLEARANCE:
        return False
    return min_distance(profile, blended_poses(pts), obstacles) >= PATH_CLEARANCE


# -- the generator -----------------------------------------------------------------------------


def _uniform(rng: np.random.Generator, bounds: tuple[float, float]) -> float:
    return float(rng.uniform(bounds[0], bounds[1]))


def _union(geoms: list[BaseGeometry]) -> Optional[BaseGeometry]:
    return shapely.union_all(geoms) if geoms else None


def _free_point(rng: np.random.Generator, lo: tuple[float, float], hi: tuple[float, float],
                obstacles: BaseGeometry, radius: float, tries: int = 50
                ) -> Optional[tuple[float, float]]:
    """A point in the box [lo, hi] whose disc of ``radius`` clears ``obstacles``."""
    if hi[0] <= lo[0] or hi[1] <= lo[1]:
        return None
    for _ in range(tries):
        p = (float(rng.uniform(lo[0], hi[0])), float(rng.uniform(lo[1], hi[1])))
        if Point(p).distance(obstacles) >= radius:
            return p
    return None


def _plan(profile: RobotProfile, start: tuple[float, float], goal: tuple[float, float],
          door: Optional[Door], offsets: tuple[float, ...], known: Optional[BaseGeometry],
          lo: tuple[float, float], hi: tuple[float, float]
          ) -> Optional[tuple[list[tuple[float, float]], str]]:
    """The shortest clear path of the module docstring's kinds, or None."""
    candidates: list[tuple[list[tuple[float, float]], str]] = [([start, goal], "straight")]
    through: list[list[tuple[float, float]]] = []
    side = 1.0 if door is not None and start[0] < door.x else -1.0  # +1: left to right
    if door is not None:
        for d in offsets:
            through.append([(door.x - side * d, door.y), (door.x + side * d, door.y)])
            candidates.append(([start, *through[-1], goal], "door"))
    grid = [(float(x), float(y)) for x in np.arange(lo[0], hi[0] + 1e-9, 0.25)
            for y in np.arange(lo[1], hi[1] + 1e-9, 0.25)]
    for w in grid:
        if door is None:
            candidates.append(([start, w, goal], "waypoint"))
            continue
        before = side * (door.x - w[0])  # > 0: on the start's side
        for pair in through:
            if before > 0.5:
                candidates.append(([start, w, *pair, goal], "door+waypoint"))
            elif before < -0.5:
                candidates.append(([start, *pair, w, goal], "door+waypoint"))

    def length(pts: list[tuple[float, float]]) -> float:
        arr = np.asarray(pts)
        return float(np.hypot(*np.diff(arr, axis=0).T).sum())

    # straight first, then the door, then by length (stable: the order is the seed's)
    order = sorted(range(len(candidates)),
                   key=lambda i: (candidates[i][1] not in ("straight", "door"),
                                  length(candidates[i][0])))
    for i in order:
        pts, kind = candidates[i]
        if path_is_clear(profile, pts, known):
            return pts, kind
    return None


def generate(seed: int, config: Union[SweepConfig, str] = "full",
             profile: Optional[RobotProfile] = None) -> SweepWorld:
    """The world of ``seed`` (same seed and config, same world).

    Raises:
        RuntimeError: no valid world in ``MAX_ATTEMPTS`` draws (a config too tight).
    """
    preset = config if isinstance(config, str) else "custom"
    cfg = PRESETS[config] if isinstance(config, str) else config
    robot = profile or load_profile(cfg.profile)
    rng = np.random.default_rng(seed)
    for attempt in range(1, MAX_ATTEMPTS + 1):
        world = _draw(rng, cfg, robot, seed, preset, attempt)
        if world is not None:
            return world
    raise RuntimeError(f"seed {seed}: no valid world in {MAX_ATTEMPTS} draws")


def _draw(rng: np.random.Generator, cfg: SweepConfig, robot: RobotProfile, seed: int,
          preset: str, attempt: int) -> Optional[SweepWorld]:
    width, height = _uniform(rng, cfg.room_width), _uniform(rng, cfg.room_height)
    walls: list[tuple[str, tuple[float, float], tuple[float, float]]] = [
        ("south", (0.0, 0.0), (width, 0.0)), ("east", (width, 0.0), (width, height)),
        ("north", (width, height), (0.0, height)), ("west", (0.0, height), (0.0, 0.0))]
    door: Optional[Door] = None
    radius = robot.footprint_radius()
    end_gap = radius + max(cfg.end_clearance, END_CLEARANCE)
    if rng.random() < cfg.door_probability:
        dw = _uniform(rng, cfg.door_width)
        dx = _uniform(rng, (0.4 * width, 0.6 * width))
        dy = _uniform(rng, (0.8 + dw / 2.0, height - 0.8 - dw / 2.0))
        door = Door(dx, dy, dw)
        walls += [("door_wall_south", (dx, 0.0), (dx, dy - dw / 2.0)),
                  ("door_wall_north", (dx, dy + dw / 2.0), (dx, height))]
    wall_geoms = [LineString([a, b]) for _, a, b in walls]
    walls_union = shapely.union_all(wall_geoms)
    # start and goal: on either side of the door, at a goal distance in range
    lo, hi = (end_gap, end_gap), (width - end_gap, height - end_gap)
    if door is None:
        start = _free_point(rng, lo, hi, walls_union, end_gap)
        goal = None
        if start is not None:
            for _ in range(50):
                goal = _free_point(rng, lo, hi, walls_union, end_gap)
                if goal is not None and (cfg.goal_distance[0] <= math.dist(start, goal)
                                         <= cfg.goal_distance[1]):
                    break
                goal = None
    else:
        left = (lo, (door.x - end_gap, hi[1]))
        right = ((door.x + end_gap, lo[1]), hi)
        sides = (left, right) if rng.random() < 0.5 else (right, left)
        start = _free_point(rng, *sides[0], walls_union, end_gap)
        goal = None
        if start is not None:
            for _ in range(50):
                goal = _free_point(rng, *sides[1], walls_union, end_gap)
                if goal is not None and (cfg.goal_distance[0] <= math.dist(start, goal)
                                         <= cfg.goal_distance[1] + 2.0):
                    break
                goal = None
    if start is None or goal is None:
        return None
    s_disc, g_disc = Point(start).buffer(end_gap), Point(goal).buffer(end_gap)
    boxes: list[Box] = []
    box_geoms: list[BaseGeometry] = []
    door_keepout = (None if door is None else
                    Polygon([(door.x - 0.6, door.y - door.width / 2 - 0.1),
                             (door.x + 0.6, door.y - door.width / 2 - 0.1),
                             (door.x + 0.6, door.y + door.width / 2 + 0.1),
                             (door.x - 0.6, door.y + door.width / 2 + 0.1)]))
    interior = Polygon([(0, 0), (width, 0), (width, height), (0, height)]).buffer(
        -cfg.wall_margin)

    def fits(box: Box) -> bool:
        poly = box.polygon()
        if not interior.contains(poly) or poly.intersects(s_disc) or poly.intersects(g_disc):
            return False
        if poly.distance(walls_union) < cfg.wall_margin:
            return False
        if box.known and door_keepout is not None and poly.intersects(door_keepout):
            return False  # a known box does not close the door (an unknown one may)
        return all(poly.distance(other) >= 0.05 for other in box_geoms)

    def draw_box(name: str, known: bool, near: Optional[BaseGeometry]) -> None:
        for _ in range(30):
            size = (_uniform(rng, cfg.box_size), _uniform(rng, cfg.box_size))
            yaw = float(rng.uniform(-math.pi / 2, math.pi / 2))
            if near is not None:
                s = _uniform(rng, cfg.on_path_position) * near.length
                a, b = near.interpolate(max(s - 0.01, 0.0)), near.interpolate(s + 0.01)
                heading = math.atan2(b.y - a.y, b.x - a.x)
                aside = _uniform(rng, cfg.on_path_offset) * (1.0 if rng.random() < 0.5
                                                              else -1.0)
                at = near.interpolate(s)
                center = (float(at.x - aside * math.sin(heading)),
                          float(at.y + aside * math.cos(heading)))
            else:
                center = (_uniform(rng, (0.0, width)), _uniform(rng, (0.0, height)))
            box = Box(name, center, size, yaw, known)
            if fits(box):
                boxes.append(box)
                box_geoms.append(box.polygon())
                return

    n_known = int(rng.integers(cfg.known_boxes[0], cfg.known_boxes[1] + 1))
    for i in range(n_known):
        across = i == 0 and rng.random() < cfg.known_on_line_probability
        draw_box(f"known_box_{i}", True, LineString([start, goal]) if across else None)
    known = _union([*wall_geoms, *box_geoms])
    grid_lo, grid_hi = (radius + 0.2, radius + 0.2), (width - radius - 0.2, height - radius - 0.2)
    planned = _plan(robot, start, goal, door, cfg.door_offset, known, grid_lo, grid_hi)
    if planned is None:
        return None
    path, plan = planned
    line = LineString(path)
    n_unknown = int(rng.integers(cfg.unknown_boxes[0], cfg.unknown_boxes[1] + 1))
    for i in range(n_unknown):
        near = line if rng.random() < cfg.on_path_probability else None
        draw_box(f"unknown_box_{i}", False, near)
    theta = math.atan2(path[1][1] - path[0][1], path[1][0] - path[0][0])
    # the start footprint, at any heading, and the goal disc clear every obstacle
    everything = _union([*wall_geoms, *box_geoms])
    assert everything is not None
    if Point(start).distance(everything) < end_gap or Point(goal).distance(everything) < end_gap:
        return None
    rounded_path = tuple((round(x, 4), round(y, 4)) for x, y in path)
    made = SweepWorld(
        seed=seed, preset=preset, width=round(width, 4), height=round(height, 4),
        walls=tuple((n, (round(a[0], 4), round(a[1], 4)), (round(b[0], 4), round(b[1], 4)))
                    for n, a, b in walls),
        door=None if door is None else Door(round(door.x, 4), round(door.y, 4),
                                            round(door.width, 4)),
        boxes=tuple(Box(b.name, (round(b.center[0], 4), round(b.center[1], 4)),
                        (round(b.size[0], 4), round(b.size[1], 4)), round(b.yaw, 4), b.known)
                    for b in boxes),
        start=(round(start[0], 4), round(start[1], 4), round(theta, 4)),
        goal=(round(goal[0], 4), round(goal[1], 4)),
        path=rounded_path, plan=plan, attempts=attempt)
    return made if not problems(made, robot) else None


def problems(world: SweepWorld, profile: Optional[RobotProfile] = None) -> list[str]:
    """What makes ``world`` invalid (empty when the module docstring's rules hold)."""
    robot = profile or load_profile("hilare2")
    found: list[str] = []
    every = _union(world.world().polygons())
    known = _union(world.world(known_only=True).polygons())
    gap = robot.footprint_radius() + END_CLEARANCE
    for label, point in (("start", world.start[:2]), ("goal", world.goal)):
        if every is not None and Point(point).distance(every) < gap - 1e-9:
            found.append(f"the {label} is within {gap:.2f} m of an obstacle")
        if not (0.0 < point[0] < world.width and 0.0 < point[1] < world.height):
            found.append(f"the {label} is outside the room")
    if world.path[0] != world.start[:2] or world.path[-1] != world.goal:
        found.append("the path does not join the start to the goal")
    if not path_is_clear(robot, world.path, known):
        found.append(f"the planned path is not clear of the known obstacles: "
                     f"{path_clearances(robot, world.path, known)}")
    if world.door is not None and not DOOR_WIDTH[0] <= world.door.width <= DOOR_WIDTH[1]:
        found.append(f"door width {world.door.width} out of {DOOR_WIDTH}")
    return found
