"""Marker builders for Foxglove and RViz: plain data, no ROS (``viz.conversions`` turns a
:class:`MarkerSpec` into a ``visualization_msgs/Marker``).

Everything is in the ``map`` frame, in the plane (z is a small per-layer offset so that layers
drawn at the same place stay visible). Topics (ARCHITECTURE §5: every run visible in Foxglove
without TF):

- ``/viz/world`` (latched): obstacle edges as LINE_LIST and solid obstacles as TRIANGLE_LIST,
  known and unknown in different colours, and a label naming the world and the robot profile;
- ``/viz/robot`` (a few Hz): footprint, trail, laser points, sonar cones, laser and sonar
  segments, Avoid's force, Band's bubbles.

A marker without points means "nothing to show now": the node sends it as a DELETE.
"""

from __future__ import annotations

import itertools
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from hilare.models.geometry import FloatArray, Pose2D
from hilare.models.robot import RobotProfile, footprint_points
from hilare.viz.scene import WorldSketch, circle

Rgba = tuple[float, float, float, float]

KINDS = ("line_list", "line_strip", "points", "triangle_list", "arrow", "text")

# Namespaces: one per layer, so that Foxglove can toggle them one by one.
NS_KNOWN_EDGES = "world/known"
NS_UNKNOWN_EDGES = "world/unknown"
NS_KNOWN_SOLIDS = "world/known_solid"
NS_UNKNOWN_SOLIDS = "world/unknown_solid"
NS_WORLD_LABEL = "world/label"
NS_FOOTPRINT = "robot/footprint"
NS_TRAIL = "robot/trail"
NS_LASER = "sensors/laser"
NS_SONAR = "sensors/sonar"
NS_LASER_SEGMENTS = "segments/laser"
NS_US_SEGMENTS = "segments/us"
NS_FORCE = "avoid/force"
NS_BUBBLES = "band/bubbles"
NS_BAND_PATH = "band/path"

# Colours (RGBA in [0, 1]); the plot uses the same ones for the same things.
KNOWN_COLOR: Rgba = (0.25, 0.25, 0.25, 1.0)
UNKNOWN_COLOR: Rgba = (0.80, 0.42, 0.10, 1.0)
KNOWN_FILL: Rgba = (0.25, 0.25, 0.25, 0.35)
UNKNOWN_FILL: Rgba = (0.80, 0.42, 0.10, 0.35)
LABEL_COLOR: Rgba = (0.1, 0.1, 0.1, 1.0)
FOOTPRINT_COLOR: Rgba = (0.10, 0.35, 0.85, 1.0)
TRAIL_COLOR: Rgba = (0.0, 0.0, 0.0, 0.8)
LASER_COLOR: Rgba = (0.85, 0.10, 0.10, 1.0)
SONAR_COLOR: Rgba = (0.15, 0.65, 0.85, 0.30)
LASER_SEGMENT_COLOR: Rgba = (0.60, 0.0, 0.30, 1.0)
US_SEGMENT_COLOR: Rgba = (0.0, 0.55, 0.35, 1.0)
FORCE_COLORS: dict[str, Rgba] = {
    "force": (0.95, 0.60, 0.0, 1.0),
    "attraction": (0.10, 0.60, 0.10, 1.0),
    "repulsion": (0.85, 0.10, 0.10, 1.0),
}
"""Arrow colour per force name; the order gives the marker ids."""
OTHER_FORCE_COLOR: Rgba = (0.5, 0.5, 0.5, 1.0)
BUBBLE_COLOR: Rgba = (0.45, 0.20, 0.75, 0.9)

# Widths [m] (line width, point size, arrow shaft diameter).
EDGE_WIDTH = 0.04
FOOTPRINT_WIDTH = 0.02
TRAIL_WIDTH = 0.015
LASER_POINT_SIZE = 0.04
SEGMENT_WIDTH = 0.05
FORCE_WIDTH = 0.05
BUBBLE_WIDTH = 0.01
LABEL_HEIGHT = 0.25
LABEL_MARGIN = 0.3  # [m] between the map and its label

# z offsets [m]: solids under edges under robot under sensors.
Z_SOLID = -0.01
Z_EDGE = 0.0
Z_ROBOT = 0.01
Z_SENSOR = 0.02
Z_SEGMENT = 0.03
Z_FORCE = 0.04

_LABEL = re.compile(r"^world (?P<world>\S*), robot (?P<profile>\S*)$")


@dataclass(frozen=True, eq=False)
class MarkerSpec:
    """One marker: a layer of map-frame geometry.

    Attributes:
        ns: namespace (a layer, e.g. ``world/known``).
        id: id within the namespace.
        kind: one of :data:`KINDS`.
        points: (N, 2) vertices in ``map`` [m]: pairs for ``line_list``, triples for
            ``triangle_list``, start and end for ``arrow``, one anchor for ``text``.
        color: RGBA in [0, 1].
        width: line width, point size or arrow shaft diameter [m] (text height for ``text``).
        text: the text of a ``text`` marker.
        z: height of the layer [m].
    """

    ns: str
    id: int
    kind: str
    points: FloatArray
    color: Rgba
    width: float
    text: str = ""
    z: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"marker {self.ns}/{self.id}: unknown kind {self.kind!r}; "
                             f"one of {', '.join(KINDS)}")
        pts = np.asarray(self.points, dtype=np.float64)
        pts = pts.reshape(-1, 2) if pts.size else np.zeros((0, 2))
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise ValueError(f"marker {self.ns}/{self.id}: points must be (N, 2), got "
                             f"{np.shape(self.points)}")
        if not np.all(np.isfinite(pts)):
            raise ValueError(f"marker {self.ns}/{self.id}: points must be finite")
        object.__setattr__(self, "points", pts)
        n = pts.shape[0]
        multiple = {"line_list": 2, "triangle_list": 3}.get(self.kind, 1)
        if n % multiple:
            raise ValueError(f"marker {self.ns}/{self.id}: a {self.kind} needs a multiple of "
                             f"{multiple} points, got {n}")
        if self.kind == "arrow" and n not in (0, 2):
            raise ValueError(f"marker {self.ns}/{self.id}: an arrow needs 2 points, got {n}")
        if self.kind == "text" and n not in (0, 1):
            raise ValueError(f"marker {self.ns}/{self.id}: a text needs 1 anchor, got {n}")
        if len(self.color) != 4 or not all(0.0 <= c <= 1.0 for c in self.color):
            raise ValueError(f"marker {self.ns}/{self.id}: color must be 4 values in [0, 1], "
                             f"got {self.color!r}")
        if not (math.isfinite(self.width) and self.width > 0.0):
            raise ValueError(f"marker {self.ns}/{self.id}: width must be > 0, got "
                             f"{self.width!r}")

    @property
    def empty(self) -> bool:
        """True when the marker has nothing to show (sent as a DELETE)."""
        return self.points.shape[0] == 0


def _pairs(edges: ArrayLike) -> FloatArray:
    """(M, 2, 2) segments as the 2M vertices of a LINE_LIST."""
    return np.asarray(edges, dtype=np.float64).reshape(-1, 2)


def _closed_polygon_edges(vertices: FloatArray) -> FloatArray:
    """(K, 2) polygon vertices as (K, 2, 2) edges, the closing one included."""
    return np.stack([vertices, np.roll(vertices, -1, axis=0)], axis=1)


def world_label(world: str, profile: str) -> str:
    """The text of the world label: ``world <name>, robot <profile>`` (``hilare plot`` reads
    the profile back from it)."""
    return f"world {world.replace(' ', '_')}, robot {profile.replace(' ', '_')}"


def parse_world_label(text: str) -> tuple[str, str]:
    """``(world, profile)`` from a :func:`world_label` text; ValueError for another text."""
    match = _LABEL.match(text.strip())
    if match is None:
        raise ValueError(f"not a world label: {text!r} (expected 'world NAME, robot PROFILE')")
    return match["world"], match["profile"]


def world_markers(sketch: WorldSketch) -> list[MarkerSpec]:
    """The ``/viz/world`` layers: known and unknown edges (LINE_LIST), known and unknown solid
    insides (TRIANGLE_LIST) and the label above the map (TEXT)."""
    markers = [
        MarkerSpec(NS_KNOWN_SOLIDS, 0, "triangle_list", sketch.known_triangles.reshape(-1, 2),
                   KNOWN_FILL, 1.0, z=Z_SOLID),
        MarkerSpec(NS_UNKNOWN_SOLIDS, 0, "triangle_list",
                   sketch.unknown_triangles.reshape(-1, 2), UNKNOWN_FILL, 1.0, z=Z_SOLID),
        MarkerSpec(NS_KNOWN_EDGES, 0, "line_list", _pairs(sketch.known_edges), KNOWN_COLOR,
                   EDGE_WIDTH, z=Z_EDGE),
        MarkerSpec(NS_UNKNOWN_EDGES, 0, "line_list", _pairs(sketch.unknown_edges),
                   UNKNOWN_COLOR, EDGE_WIDTH, z=Z_EDGE),
    ]
    bounds = sketch.bounds()
    anchor = (np.array([[(bounds[0] + bounds[2]) / 2.0, bounds[3] + LABEL_MARGIN]])
              if bounds is not None else np.zeros((1, 2)))
    markers.append(MarkerSpec(NS_WORLD_LABEL, 0, "text", anchor, LABEL_COLOR, LABEL_HEIGHT,
                              text=world_label(sketch.name, sketch.profile), z=Z_EDGE))
    return markers


def sketch_from_markers(markers: Iterable[MarkerSpec]) -> WorldSketch:
    """The world drawn by :func:`world_markers` (for ``hilare plot`` on a recording).

    Raises:
        ValueError: none of the markers is a world layer.
    """
    layers: dict[str, list[FloatArray]] = {}
    name, profile = "", ""
    for marker in markers:
        if marker.ns == NS_WORLD_LABEL:
            try:
                name, profile = parse_world_label(marker.text)
            except ValueError:
                name = marker.text
        layers.setdefault(marker.ns, []).append(marker.points)
    if not set(layers) & {NS_KNOWN_EDGES, NS_UNKNOWN_EDGES, NS_KNOWN_SOLIDS,
                          NS_UNKNOWN_SOLIDS}:
        raise ValueError(f"no world layer among the markers (namespaces: "
                         f"{', '.join(sorted(layers)) or 'none'})")

    def gather(ns: str) -> FloatArray:
        parts = layers.get(ns, [])
        return np.concatenate(parts) if parts else np.zeros((0, 2))

    return WorldSketch.from_arrays(
        name, gather(NS_KNOWN_EDGES), gather(NS_UNKNOWN_EDGES), gather(NS_KNOWN_SOLIDS),
        gather(NS_UNKNOWN_SOLIDS), profile)


def footprint_marker(profile: RobotProfile, pose: Pose2D) -> MarkerSpec:
    """The footprint outline at ``pose`` (LINE_LIST of its edges), plus a heading tick from
    the reference point (middle of the motor-wheel axis, digest §3.5) to the front edge."""
    vertices = footprint_points(profile, pose)
    front = float(np.max(profile.footprint[:, 0]))
    heading = np.array([[pose.x, pose.y], pose.transform_points(np.array([front, 0.0]))])
    pts = np.concatenate([_pairs(_closed_polygon_edges(vertices)), heading])
    return MarkerSpec(NS_FOOTPRINT, 0, "line_list", pts, FOOTPRINT_COLOR, FOOTPRINT_WIDTH,
                      z=Z_ROBOT)


def trail_marker(positions: ArrayLike) -> MarkerSpec:
    """The path driven so far (LINE_STRIP); fewer than 2 positions draw nothing."""
    pts = np.asarray(positions, dtype=np.float64).reshape(-1, 2)
    return MarkerSpec(NS_TRAIL, 0, "line_strip", pts if len(pts) >= 2 else np.zeros((0, 2)),
                      TRAIL_COLOR, TRAIL_WIDTH, z=Z_ROBOT)


def laser_marker(points: ArrayLike) -> MarkerSpec:
    """Laser hits in ``map`` (POINTS), see :func:`hilare.viz.scene.scan_points`."""
    return MarkerSpec(NS_LASER, 0, "points", np.asarray(points, dtype=np.float64),
                      LASER_COLOR, LASER_POINT_SIZE, z=Z_SENSOR)


def sonar_marker(cones: Sequence[FloatArray]) -> MarkerSpec:
    """Sonar cones (TRIANGLE_LIST): each cone, apex then far arc (see
    :func:`hilare.viz.scene.sonar_cone`), becomes a fan of triangles apex-arc[i]-arc[i+1]."""
    triangles = []
    for cone in cones:
        apex, arc = cone[0], cone[1:]
        for a, b in itertools.pairwise(arc):
            triangles.append(np.stack([apex, a, b]))
    pts = np.concatenate(triangles) if triangles else np.zeros((0, 2))
    return MarkerSpec(NS_SONAR, 0, "triangle_list", pts, SONAR_COLOR, 1.0, z=Z_SENSOR)


def segments_marker(ns: str, segments: ArrayLike, color: Rgba) -> MarkerSpec:
    """Map-frame segments (M, 2, 2) as a LINE_LIST (laser: :data:`NS_LASER_SEGMENTS`, sonar:
    :data:`NS_US_SEGMENTS`)."""
    return MarkerSpec(ns, 0, "line_list", _pairs(segments), color, SEGMENT_WIDTH,
                      z=Z_SEGMENT)


def force_markers(origin: ArrayLike, vectors: Mapping[str, ArrayLike],
                  metres_per_unit: float = 1.0) -> list[MarkerSpec]:
    """One ARROW per named force from ``origin`` (map frame), scaled by ``metres_per_unit``
    (Avoid's attraction and repulsion, [K ch. 1]); a zero or non-finite force draws nothing.
    Ids follow :data:`FORCE_COLORS` (other names after them, sorted), so each force keeps its
    marker from one publication to the next."""
    o = np.asarray(origin, dtype=np.float64).reshape(2)
    names = list(FORCE_COLORS) + sorted(set(vectors) - set(FORCE_COLORS))
    out = []
    for marker_id, name in enumerate(names):
        if name not in vectors:
            continue
        v = np.asarray(vectors[name], dtype=np.float64).reshape(2) * metres_per_unit
        drawable = bool(np.all(np.isfinite(o)) and np.all(np.isfinite(v)) and np.any(v))
        out.append(MarkerSpec(NS_FORCE, marker_id, "arrow",
                              np.stack([o, o + v]) if drawable else np.zeros((0, 2)),
                              FORCE_COLORS.get(name, OTHER_FORCE_COLOR), FORCE_WIDTH,
                              text=name, z=Z_FORCE))
    return out


def band_markers(centres: ArrayLike, radii: ArrayLike) -> list[MarkerSpec]:
    """Band bubbles B(p, r) ([K Def. 6.3.1], digest part III §2.5) as circles (LINE_LIST) and
    the band through their centres (LINE_STRIP). Bubbles with a non-finite centre or radius
    are skipped."""
    c = np.asarray(centres, dtype=np.float64).reshape(-1, 2)
    r = np.asarray(radii, dtype=np.float64).reshape(-1)
    if r.shape[0] != c.shape[0]:
        raise ValueError(f"{c.shape[0]} bubble centres for {r.shape[0]} radii")
    keep = np.all(np.isfinite(c), axis=1) & np.isfinite(r) & (r >= 0.0)
    rings = [_pairs(_closed_polygon_edges(circle(p, radius)))
             for p, radius in zip(c[keep], r[keep], strict=True)]
    ring_pts = np.concatenate(rings) if rings else np.zeros((0, 2))
    path = c[keep] if int(keep.sum()) >= 2 else np.zeros((0, 2))
    return [MarkerSpec(NS_BUBBLES, 0, "line_list", ring_pts, BUBBLE_COLOR, BUBBLE_WIDTH,
                       z=Z_SEGMENT),
            MarkerSpec(NS_BAND_PATH, 0, "line_strip", path, BUBBLE_COLOR, TRAIL_WIDTH,
                       z=Z_SEGMENT)]
