"""``hilare plot``: one PNG of a recorded run (matplotlib, Agg backend, no screen needed).

Top: the map in metres, equal aspect — known and unknown obstacles, the true and odometric
trajectories, the references the modules wrote, and at each snapshot instant the footprint,
laser hits, sonar echo cones, laser and sonar segments (and Band's bubbles and Avoid's forces
when recorded), coloured by snapshot time. Bottom: the timeline of each module's activities
(bars, with their outcome) and of its other requests (diamonds, red when refused).

Every sensor sample is drawn with the true pose at its own date (see
:mod:`hilare.viz.scene`); references and odometry are in ``odom``, drawn in ``map`` as they
are (odom ≈ map up to the drift the two trajectories show). Moving obstacles are drawn where
the last recorded ``/viz/world`` put them (``--world``: where they were at t = 0).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Any, Optional

import matplotlib

matplotlib.use("Agg")  # before pyplot: files only, never a window

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.cm import ScalarMappable
from matplotlib.collections import LineCollection, PolyCollection
from matplotlib.colors import Normalize
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from mpl_toolkits.axes_grid1 import make_axes_locatable

from hilare.models.geometry import FloatArray
from hilare.models.robot import RobotProfile, footprint_points, load_profile
from hilare.models.world import World
from hilare.viz import markers as mk
from hilare.viz.markers import sketch_from_markers
from hilare.viz.run_record import WORLD_TOPIC, PlotError, RunRecord, read_run
from hilare.viz.scene import (
    WorldSketch,
    band_in_map,
    circle,
    force_in_map,
    scan_in_map,
    segments_in_map,
    sonar_in_map,
)

FIGURE_WIDTH = 12.0  # [in]
MAP_WIDTH = 9.3  # [in] the map's width in the figure (matplotlib's default margins)
MAP_HEIGHT_RANGE = (3.0, 10.0)  # [in] the map's height follows its aspect within these
COLORBAR_ROOM = 0.9  # [in] under the map
ROW_GAP = 0.55  # [in] between the colour bar and the timeline's title
TOP_MARGIN = 0.45  # [in] for the map's title
BOTTOM_MARGIN = 0.6  # [in] for the time axis label
TIMELINE_HEIGHT = 2.4  # [in]
FORCE_ARROW_LENGTH = 1.0  # [m] drawn length of the largest force of the run
DPI = 110
SNAPSHOT_CMAP = "viridis"
TRUTH_STYLE: dict[str, Any] = {"color": "black", "linewidth": 1.6}
ODOMETRY_STYLE: dict[str, Any] = {"color": "tab:red", "linewidth": 1.2, "linestyle": "--"}
REFERENCE_COLORS = ("tab:green", "tab:purple", "tab:brown", "tab:pink", "tab:olive")
LASER_POINT_SIZE = 4.0  # [pt²]
SONAR_ALPHA = 0.07
INSIDE_LABEL_FRACTION = 0.15  # an activity bar this wide (of the run) holds its label
MAP_MARGIN = 0.4  # [m] around the map
OUTCOME_COLORS = {"SUCCEEDED": "tab:green", "OK": "tab:green", "ABORTED": "tab:red",
                  "CANCELED": "tab:orange", "INTERRUPTED": "tab:orange", "running": "0.6",
                  "ended": "0.45"}
FAILED_COLOR = "tab:red"  # any other report


def _rgb(color: mk.Rgba) -> tuple[float, float, float, float]:
    return (color[0], color[1], color[2], color[3])


@dataclass
class PlotResult:
    """What was drawn, for the command's summary line."""

    output: str
    snapshots: int
    layers: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


def _outcome_color(outcome: str) -> str:
    return OUTCOME_COLORS.get(outcome, FAILED_COLOR)


def _draw_world(ax: Axes, sketch: WorldSketch, legend: list[Any]) -> None:
    for triangles, fill in ((sketch.known_triangles, mk.KNOWN_FILL),
                            (sketch.unknown_triangles, mk.UNKNOWN_FILL)):
        if triangles.size:
            ax.add_collection(PolyCollection(list(triangles), facecolors=[_rgb(fill)],
                                             edgecolors="none", zorder=1))
    for edges, color, label in ((sketch.known_edges, mk.KNOWN_COLOR,
                                 "known obstacle (in the map)"),
                                (sketch.unknown_edges, mk.UNKNOWN_COLOR,
                                 "unknown obstacle (sensed only)")):
        if edges.size:
            ax.add_collection(LineCollection(list(edges), colors=[_rgb(color)], linewidths=2.2,
                                             zorder=2))
            legend.append(Patch(facecolor=(*_rgb(color)[:3], 0.35), edgecolor=_rgb(color),
                                linewidth=2.0, label=label))


def _draw_snapshots(ax: Axes, record: RunRecord, profile: RobotProfile, legend: list[Any],
                    layers: list[str], bounds: list[FloatArray]) -> Normalize:
    """Footprints and sensor data at each snapshot; appends what it drew to ``bounds``."""
    norm = Normalize(record.start, max(record.end, record.start + 1e-6))
    cmap = plt.get_cmap(SNAPSHOT_CMAP)
    mounts = {s.index: s.mount for s in profile.sonars}
    pose_at = record.truth.at
    drawn: set[str] = set()
    forces = {snap.time: placed for snap in record.snapshots if snap.force is not None
              and (placed := force_in_map(snap.force, pose_at)) is not None}
    largest = max((float(np.linalg.norm(v)) for _, vectors in forces.values()
                   for v in vectors.values() if np.all(np.isfinite(v))), default=0.0)
    force_scale = FORCE_ARROW_LENGTH / largest if largest > 0.0 else 1.0
    for snap in record.snapshots:
        color = cmap(norm(snap.time))
        pose = pose_at(snap.time)
        if pose is not None:
            outline = footprint_points(profile, pose)
            ax.fill(outline[:, 0], outline[:, 1], facecolor="none", edgecolor=color,
                    linewidth=1.3, zorder=5)
            nose = pose.transform_points(np.array([float(profile.footprint[:, 0].max()), 0.0]))
            ax.plot([pose.x, nose[0]], [pose.y, nose[1]], color=color, linewidth=1.3,
                    zorder=5)
            drawn.add("footprint")
        if snap.sonar:
            cones = sonar_in_map(snap.sonar, pose_at, mounts)
            if cones:
                # the echo lies somewhere on the far arc: arcs at every snapshot, whole cones
                # only at the last one (32 overlapping sectors per snapshot hide the map)
                ax.add_collection(LineCollection([c[1:] for c in cones], colors=[color],
                                                 linewidths=1.2, zorder=3))
                if snap is record.snapshots[-1]:
                    ax.add_collection(PolyCollection(cones, facecolors=[color],
                                                     alpha=SONAR_ALPHA, edgecolors="none",
                                                     zorder=3))
                drawn.add("sonar")
                bounds.append(np.concatenate(cones))
        if snap.scan is not None:
            hits = scan_in_map(snap.scan, pose_at, profile.laser.mount)
            if hits is not None and hits.size:
                ax.scatter(hits[:, 0], hits[:, 1], s=LASER_POINT_SIZE, color=[color],
                           linewidths=0, zorder=4)
                drawn.add("laser")
                bounds.append(hits)
        for source, seg_color in (("laser", mk.LASER_SEGMENT_COLOR),
                                  ("us", mk.US_SEGMENT_COLOR)):
            sample = snap.segments.get(source)
            if sample is None:
                continue
            segments, _ = segments_in_map(sample, pose_at)
            if segments.size:
                ax.add_collection(LineCollection(list(segments), colors=[_rgb(seg_color)],
                                                 linewidths=2.4, zorder=6))
                drawn.add(f"{source} segments")
                bounds.append(segments.reshape(-1, 2))
        if snap.band is not None:
            bubbles = band_in_map(snap.band, pose_at)
            if bubbles is not None and bubbles[0].size:
                centres, radii = bubbles
                rings = [circle(c, r) for c, r in zip(centres, radii, strict=True)
                         if np.all(np.isfinite(c)) and math.isfinite(r) and r >= 0.0]
                ax.add_collection(PolyCollection(rings, facecolors="none",
                                                 edgecolors=[_rgb(mk.BUBBLE_COLOR)],
                                                 linewidths=0.8, zorder=6))
                ax.plot(centres[:, 0], centres[:, 1], color=_rgb(mk.BUBBLE_COLOR),
                        linewidth=0.8, zorder=6)
                drawn.add("band")
        placed = forces.get(snap.time)
        if placed is not None:
            origin, vectors = placed
            for name, vector in vectors.items():
                if np.any(vector) and np.all(np.isfinite(vector)):
                    tip = origin + vector * force_scale
                    ax.annotate("", xy=(float(tip[0]), float(tip[1])),
                                xytext=(float(origin[0]), float(origin[1])),
                                arrowprops={"arrowstyle": "->", "linewidth": 1.4,
                                            "color": _rgb(mk.FORCE_COLORS.get(
                                                name, mk.OTHER_FORCE_COLOR))},
                                zorder=7)
                    drawn.add(f"force {name}")
    grey = "0.35"
    entries = {
        "footprint": Line2D([], [], color=grey, linewidth=1.3,
                            label="footprint at snapshots (colour = time)"),
        "laser": Line2D([], [], color=grey, marker=".", linestyle="none",
                        label="laser hits (/scan)"),
        "sonar": Patch(facecolor=grey, alpha=0.3, edgecolor=grey,
                       label="sonar echoes: arcs; cones at the last snapshot (/sonar)"),
        "laser segments": Line2D([], [], color=_rgb(mk.LASER_SEGMENT_COLOR), linewidth=2.4,
                                 label="laser segments (/laser/segments)"),
        "us segments": Line2D([], [], color=_rgb(mk.US_SEGMENT_COLOR), linewidth=2.4,
                              label="sonar segments (/us/segments)"),
        "band": Line2D([], [], color=_rgb(mk.BUBBLE_COLOR), marker="o", fillstyle="none",
                       linestyle="none", label="band bubbles (/band/state)"),
    }
    for key, entry in entries.items():
        if key in drawn:
            legend.append(entry)
            layers.append(key)
    for key in sorted(k for k in drawn if k.startswith("force ")):
        name = key.removeprefix("force ")
        legend.append(Line2D([], [], color=_rgb(mk.FORCE_COLORS.get(
            name, mk.OTHER_FORCE_COLOR)), marker=">",
            label=f"Avoid {name} (/avoid/force; {FORCE_ARROW_LENGTH:g} m = {largest:.3g})"))
        layers.append(key)
    return norm


def _draw_paths(ax: Axes, record: RunRecord, legend: list[Any], layers: list[str]) -> None:
    truth = record.truth.positions
    ax.plot(truth[:, 0], truth[:, 1], zorder=8, **TRUTH_STYLE)
    legend.append(Line2D([], [], label="ground truth (/sim/truth)",
                         **TRUTH_STYLE))
    ax.plot(*truth[0], marker="o", color="black", markersize=6, zorder=9, linestyle="none")
    ax.plot(*truth[-1], marker="s", color="black", markersize=6, zorder=9, linestyle="none")
    legend.append(Line2D([], [], marker="o", color="black", linestyle="none",
                         label="start (o), end (square)"))
    layers.append("truth")
    if len(record.odometry):
        odo = record.odometry.positions
        ax.plot(odo[:, 0], odo[:, 1], zorder=8, **ODOMETRY_STYLE)
        legend.append(Line2D([], [], label=f"odometry ({record.odometry_topic})",
                             **ODOMETRY_STYLE))
        layers.append("odometry")
    for k, (topic, points) in enumerate(sorted(record.references.items())):
        if not points.size:
            continue
        color = REFERENCE_COLORS[k % len(REFERENCE_COLORS)]
        ax.plot(points[:, 0], points[:, 1], color=color, linestyle=":", linewidth=1.8,
                zorder=7)
        legend.append(Line2D([], [], color=color, linestyle=":", linewidth=1.8,
                             label=f"reference {topic}"))
        layers.append(f"reference {topic}")
    if record.collisions.size:
        ax.scatter(record.collisions[:, 0], record.collisions[:, 1], marker="x", s=40,
                   color="red", zorder=10)
        legend.append(Line2D([], [], marker="x", color="red", linestyle="none",
                             label="in collision"))
        layers.append("collisions")


def _limits(ax: Axes, record: RunRecord, sketch: Optional[WorldSketch],
            profile: RobotProfile, sensed: list[FloatArray]) -> None:
    """The map when there is one, else the trajectory and what was sensed, plus a margin."""
    radius = profile.footprint_radius()
    points = [record.truth.positions - radius, record.truth.positions + radius]
    bounds = sketch.bounds() if sketch is not None else None
    if bounds is not None:
        points.append(np.array([bounds[:2], bounds[2:]]))
    else:
        points += sensed
    everything = np.concatenate([p.reshape(-1, 2) for p in points])
    lo = everything.min(axis=0) - MAP_MARGIN
    hi = everything.max(axis=0) + MAP_MARGIN
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])


def _spaced_ticks(times: list[float], span: float, fraction: float = 0.05) -> list[float]:
    """``times`` without those closer than ``fraction`` of ``span`` to the previous kept one
    (the last one is always kept)."""
    kept: list[float] = []
    for t in times:
        if kept and t - kept[-1] < fraction * span:
            if t == times[-1]:
                kept[-1] = t
            continue
        kept.append(t)
    return kept


def _draw_timeline(ax: Axes, record: RunRecord, norm: Normalize) -> None:
    modules = sorted({a.module for a in record.activities} | {r.module for r in record.requests})
    rows = {m: i for i, m in enumerate(modules)}
    cmap = plt.get_cmap(SNAPSHOT_CMAP)
    for snap in record.snapshots:
        ax.axvline(snap.time, color=cmap(norm(snap.time)), linewidth=1.0, alpha=0.7, zorder=1)
    span = max(record.end - record.start, 1e-6)
    for bar in record.activities:
        end = bar.end if bar.end is not None else record.end
        y = rows[bar.module]
        ax.barh(y, max(end - bar.start, 1e-3), left=bar.start, height=0.5,
                color=_outcome_color(bar.outcome), alpha=0.85, zorder=2)
        label = f"{bar.request} #{bar.id}: {bar.outcome}"
        if end - bar.start >= INSIDE_LABEL_FRACTION * span:
            ax.text(bar.start + 0.01 * span, y, label, fontsize=7.5, va="center", ha="left",
                    color="white", fontweight="bold", zorder=3)
        else:
            ax.text(end + 0.005 * span, y, label, fontsize=7.5, va="center", ha="left",
                    zorder=3)
    for mark in record.requests:
        ok = mark.report == "OK" and not mark.rejected
        ax.plot(mark.time, rows[mark.module], marker="D", markersize=6, linestyle="none",
                color="tab:green" if ok else FAILED_COLOR, markeredgecolor="black",
                markeredgewidth=0.5, zorder=4)
        if not ok:
            ax.text(mark.time, rows[mark.module] - 0.32, mark.report, fontsize=7, va="top",
                    ha="center", color=FAILED_COLOR, zorder=4)
    ax.set_yticks(range(len(modules)), modules)
    ax.set_ylim(-0.7, max(len(modules), 1) - 0.2)
    ax.set_xlim(record.start, max(record.end, record.start + 1e-6))
    ax.set_xlabel("time [s] (simulated)")
    ax.set_title("requests and reports: activities (bars, outcome), other requests "
                 "(diamonds, red = refused or failed)", fontsize=9)
    ax.grid(axis="x", alpha=0.3)
    if not modules:
        ax.text(0.5, 0.5, "no control poster recorded", transform=ax.transAxes, ha="center",
                va="center", color="0.4")


def plot_run(record: RunRecord, output: str, sketch: Optional[WorldSketch],
             profile: RobotProfile, title: str = "") -> PlotResult:
    """Draw ``record`` into the PNG file ``output``; ``sketch`` None draws no map.

    Raises:
        ValueError: the output directory does not exist or the file cannot be written.
    """
    folder = os.path.dirname(os.path.abspath(output))
    if not os.path.isdir(folder):
        raise ValueError(f"cannot write {output}: no directory {folder}")
    result = PlotResult(output=output, snapshots=len(record.snapshots), notes=list(record.notes))
    fig = plt.figure(figsize=(FIGURE_WIDTH, MAP_HEIGHT_RANGE[1]), dpi=DPI)
    try:
        grid = fig.add_gridspec(2, 1, height_ratios=(3.4, 1.0), hspace=0.25)
        ax = fig.add_subplot(grid[0])
        legend: list[Any] = []
        if sketch is not None:
            _draw_world(ax, sketch, legend)
            result.layers.append("world")
        else:
            ax.text(0.01, 0.99, "no map: the recording has no /viz/world and no --world was "
                    "given", transform=ax.transAxes, va="top", fontsize=8, color="0.4")
        _draw_paths(ax, record, legend, result.layers)
        sensed: list[FloatArray] = []
        norm = _draw_snapshots(ax, record, profile, legend, result.layers, sensed)
        _limits(ax, record, sketch, profile, sensed)
        # the figure's height follows the map's aspect: no empty band around a long map
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        map_height = float(np.clip(MAP_WIDTH * (y1 - y0) / (x1 - x0), *MAP_HEIGHT_RANGE))
        map_row = map_height + COLORBAR_ROOM  # the colour bar takes its room from the map's
        height = map_row + ROW_GAP + TIMELINE_HEIGHT + TOP_MARGIN + BOTTOM_MARGIN
        fig.set_size_inches(FIGURE_WIDTH, height)
        grid.set_height_ratios((map_row, TIMELINE_HEIGHT))
        grid.update(top=1.0 - TOP_MARGIN / height, bottom=BOTTOM_MARGIN / height,
                    hspace=ROW_GAP / ((map_row + TIMELINE_HEIGHT) / 2.0))  # of the mean row
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x [m] (map)")
        ax.set_ylabel("y [m] (map)")
        ax.grid(alpha=0.25)
        ax.set_title(title, fontsize=10)
        ax.legend(handles=legend, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8,
                  frameon=False, borderaxespad=0.0)
        # a divider keeps the colour bar against the map whatever the equal aspect leaves
        cax = make_axes_locatable(ax).append_axes("bottom", size="2.5%", pad=0.55)
        colorbar = fig.colorbar(ScalarMappable(norm=norm, cmap=SNAPSHOT_CMAP), cax=cax,
                                orientation="horizontal")
        colorbar.set_label("snapshot time [s] (colour of footprints, laser hits, sonar echoes)",
                           fontsize=8)
        colorbar.set_ticks(_spaced_ticks([s.time for s in record.snapshots],
                                         record.end - record.start))
        colorbar.ax.tick_params(labelsize=7)
        _draw_timeline(fig.add_subplot(grid[1]), record, norm)
        try:
            fig.savefig(output, bbox_inches="tight")
        except OSError as exc:
            raise ValueError(f"cannot write {output}: {exc.strerror or exc}") from exc
    finally:
        plt.close(fig)
    return result


DEFAULT_PROFILE = "hilare2"


def plot_recording(path: str, output: str, world: Optional[str] = None,
                   profile: Optional[str] = None, every: Optional[float] = None) -> PlotResult:
    """``hilare plot``: read the recording ``path`` and draw it into ``output``.

    The world is the recording's ``/viz/world`` unless ``world`` (a shipped name or a YAML
    file) is given; the robot profile is ``profile``, else the one the recording's world label
    names, else :data:`DEFAULT_PROFILE`.

    Raises:
        PlotError: unreadable recording, no ground truth, bad ``world``/``profile``/``every``.
    """
    record = read_run(path, every)
    notes = list(record.notes)
    recorded: Optional[WorldSketch] = None
    if record.world_markers:
        try:
            recorded = sketch_from_markers(record.world_markers)
        except ValueError as exc:
            notes.append(f"{WORLD_TOPIC} unusable ({exc})")
    sketch = recorded
    if world is not None:
        try:
            sketch = WorldSketch.from_world(World.from_yaml(world))
        except (FileNotFoundError, ValueError) as exc:
            raise PlotError(f"--world {world}: {exc}") from exc
    elif sketch is None:
        notes.append(f"no map drawn: the recording has no {WORLD_TOPIC} and no --world was "
                     f"given")
    profile_source = profile or (recorded.profile if recorded is not None else "") or ""
    if not profile_source:
        profile_source = DEFAULT_PROFILE
        notes.append(f"robot profile not recorded: using {DEFAULT_PROFILE} (give --profile)")
    try:
        robot = load_profile(profile_source)
    except (FileNotFoundError, ValueError) as exc:
        raise PlotError(f"robot profile {profile_source}: {exc}") from exc
    world_name = sketch.name if sketch is not None else "none"
    title = (f"{os.path.basename(os.path.normpath(path))}: world {world_name}, robot "
             f"{robot.name}, {record.end - record.start:.1f} s, min clearance "
             f"{record.min_clearance:.2f} m, {len(record.collisions)} samples in collision")
    result = plot_run(record, output, sketch, robot, title)
    result.notes = notes
    return result
