"""Robot profiles: footprint, wheel geometry, limits, laser and 32-sonar ring, from YAML.

Profiles ship in ``models/profiles/`` (``hilare2``, ``hilare2_trailer2003``, ``hilare2_drift``)
and are loaded with :func:`load_profile`. Most Hilare2 numbers are not in the sources; the
shipped files mark each guessed value ``# guess`` with the digest section it comes from
(``seed-architecture.md`` §3.1 sonars, §3.4 laser, §3.5 robot).

Profile file format (lengths in metres, angles in degrees, speeds in SI units)::

    name: hilare2
    extends: hilare2            # optional: a shipped profile name or a path (relative to this
                                # file); its mappings are merged key by key, lists replaced
    description: free text      # optional
    footprint: [[x, y], ...]    # base_link polygon, >= 3 points, containing the origin
    wheel_base: 0.60            # motor-wheel axle length E
    wheel_radius: 0.10
    v_max: 0.40                 # m/s
    w_max: 0.8                  # rad/s
    a_max: 0.3                  # m/s²
    alpha_max: 0.6              # rad/s²
    control_point_distance: 0.30
    odometry: {right_radius_error: 0.0, left_radius_error: 0.0, wheel_base_error: 0.0}
    laser: {x, y, yaw_deg, angle_min_deg, angle_max_deg, angle_increment_deg, range_min,
            range_max, sigma, rate_hz, frame_id}
    sonar_model: {cone_half_angle_deg, rays_per_cone, range_min, range_max, noise_sigma,
                  noise_fraction, specular_critical_angle_deg, crosstalk, period, sound_speed}
    sonars: [{index, face, x, y, yaw_deg}, ...]

Every key of ``laser``, ``sonar_model`` and ``odometry`` is optional (the dataclass defaults
apply); unknown keys are refused.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional, Union

import numpy as np
import shapely
import yaml
from shapely.geometry import Point, Polygon

from hilare.models.geometry import IDENTITY, FloatArray, Pose2D
from hilare.models.kinematics import KinematicLimits, OdometryErrors

PROFILES_DIR = Path(__file__).resolve().parent / "profiles"
"""Directory of the robot profiles shipped with the package."""

FACES = ("front", "left", "rear", "right")
"""Hilare2's four sonar faces, as the ultrasonic segmentation uses them [K B.2]."""

ProfileSource = Union[str, Path, Mapping[str, Any]]


@dataclass(frozen=True)
class LaserSpec:
    """A horizontal scanning range finder (REP-117 conventions in :mod:`hilare.models.sensors`).

    Defaults after [B] (180°, 0.5°, σ ≈ 15 mm) and the digest §3.4 proposal (0.1-8 m, 10 Hz).
    """

    mount: Pose2D = IDENTITY
    angle_min: float = -math.pi / 2.0
    angle_max: float = math.pi / 2.0
    angle_increment: float = math.radians(0.5)
    range_min: float = 0.1
    range_max: float = 8.0
    sigma: float = 0.015
    rate_hz: float = 10.0
    frame_id: str = "laser"

    def __post_init__(self) -> None:
        if not self.mount.is_finite:
            raise ValueError(f"laser mount must be finite, got {self.mount}")
        if not self.angle_min < self.angle_max:
            raise ValueError(
                f"laser angle_min must be < angle_max, got {self.angle_min}, {self.angle_max}"
            )
        if self.angle_max - self.angle_min > 2.0 * math.pi + 1e-9:
            raise ValueError("laser field of view must not exceed 360°")
        if not self.angle_increment > 0.0:
            raise ValueError(f"laser angle_increment must be > 0, got {self.angle_increment}")
        steps = (self.angle_max - self.angle_min) / self.angle_increment
        if abs(steps - round(steps)) > 1e-6:
            raise ValueError(
                "laser field of view must be a whole number of increments, got "
                f"{math.degrees(self.angle_max - self.angle_min)}° / "
                f"{math.degrees(self.angle_increment)}°"
            )
        _check_ranges("laser", self.range_min, self.range_max)
        if not self.sigma >= 0.0:
            raise ValueError(f"laser sigma must be >= 0, got {self.sigma}")
        if not self.rate_hz > 0.0:
            raise ValueError(f"laser rate_hz must be > 0, got {self.rate_hz}")

    @property
    def beam_count(self) -> int:
        """Number of beams, both ends included (361 for 180° at 0.5°)."""
        return round((self.angle_max - self.angle_min) / self.angle_increment) + 1

    def angles(self) -> FloatArray:
        """Beam angles in the laser frame [rad], ``angle_min + i·angle_increment``."""
        return self.angle_min + self.angle_increment * np.arange(self.beam_count, dtype=np.float64)


@dataclass(frozen=True)
class SonarSpec:
    """One sonar of the ring: its number on the belt (1-based), mount pose, robot face."""

    index: int
    mount: Pose2D
    face: str

    def __post_init__(self) -> None:
        if isinstance(self.index, bool) or not isinstance(self.index, int) or self.index < 1:
            raise ValueError(f"sonar index must be an integer >= 1, got {self.index!r}")
        if not self.mount.is_finite:
            raise ValueError(f"sonar {self.index}: mount must be finite, got {self.mount}")
        if not self.face:
            raise ValueError(f"sonar {self.index}: face must be a non-empty name")

    @property
    def frame_id(self) -> str:
        """REP-105-style frame name, ``sonar_<index>``."""
        return f"sonar_{self.index}"


@dataclass(frozen=True)
class SonarModelSpec:
    """How every sonar of the ring senses (digest §3.1 proposed defaults, all guesses).

    Attributes:
        cone_half_angle: half opening of the detection cone [rad].
        rays_per_cone: rays sampling the cone, odd so that the axis is one of them.
        range_min, range_max: detection limits [m].
        noise_sigma, noise_fraction: Gaussian σ = noise_sigma + noise_fraction·range [m].
        specular_critical_angle: on smooth segments, echoes from an incidence (angle to the
            surface normal) larger than this are lost [rad].
        crosstalk: simulate rebounds between neighbours of a face (Simult mode only).
        period: acquisition period [s] ([K] 50 ms).
        sound_speed: [m/s], to report times of flight.
    """

    cone_half_angle: float = math.radians(15.0)
    rays_per_cone: int = 5
    range_min: float = 0.15
    range_max: float = 4.0
    noise_sigma: float = 0.01
    noise_fraction: float = 0.01
    specular_critical_angle: float = math.radians(25.0)
    crosstalk: bool = False
    period: float = 0.05
    sound_speed: float = 343.0

    def __post_init__(self) -> None:
        if not 0.0 <= self.cone_half_angle < math.pi / 2.0:
            raise ValueError(
                f"sonar cone_half_angle must be in [0°, 90°), got "
                f"{math.degrees(self.cone_half_angle)}°"
            )
        n = self.rays_per_cone
        if isinstance(n, bool) or not isinstance(n, int) or n < 1 or n % 2 == 0:
            raise ValueError(
                f"sonar rays_per_cone must be an odd integer >= 1 (the axis is one ray), got {n!r}"
            )
        _check_ranges("sonar", self.range_min, self.range_max)
        if not (self.noise_sigma >= 0.0 and self.noise_fraction >= 0.0):
            raise ValueError(
                f"sonar noise must be >= 0, got {self.noise_sigma}, {self.noise_fraction}"
            )
        if not 0.0 <= self.specular_critical_angle <= math.pi / 2.0:
            raise ValueError(
                "sonar specular_critical_angle must be in [0°, 90°], got "
                f"{math.degrees(self.specular_critical_angle)}°"
            )
        if not self.period > 0.0:
            raise ValueError(f"sonar period must be > 0, got {self.period}")
        if not self.sound_speed > 0.0:
            raise ValueError(f"sound_speed must be > 0, got {self.sound_speed}")

    def ray_offsets(self) -> FloatArray:
        """Angles of the cone rays relative to the axis [rad], axis in the middle."""
        if self.rays_per_cone == 1:
            return np.zeros(1)
        return np.linspace(-self.cone_half_angle, self.cone_half_angle, self.rays_per_cone)


@dataclass(frozen=True, eq=False)
class RobotProfile:
    """Everything the simulator and the models need to know about one robot.

    Attributes:
        name: profile name.
        footprint: (N, 2) body polygon in ``base_link`` [m] (origin: middle of the wheel axis).
        wheel_base: motor-wheel axle length E [m].
        wheel_radius: motor-wheel radius r [m].
        v_max, w_max, a_max, alpha_max: limits [m/s, rad/s, m/s², rad/s²].
        control_point_distance: dc, distance of the control point ahead of the axis [m].
        laser: the range finder.
        sonars: the ring, in belt order per face.
        sonar_model: how the sonars sense.
        odometry: relative errors of the odometric geometry (zero: ideal odometry).
        description: free text.
    """

    name: str
    footprint: FloatArray
    wheel_base: float
    wheel_radius: float
    v_max: float
    w_max: float
    a_max: float
    alpha_max: float
    control_point_distance: float
    laser: LaserSpec = field(default_factory=LaserSpec)
    sonars: tuple[SonarSpec, ...] = ()
    sonar_model: SonarModelSpec = field(default_factory=SonarModelSpec)
    odometry: OdometryErrors = field(default_factory=OdometryErrors)
    description: str = ""

    def __post_init__(self) -> None:
        fp = np.array(self.footprint, dtype=np.float64)
        if fp.ndim != 2 or fp.shape[1] != 2 or fp.shape[0] < 3:
            raise ValueError(f"profile {self.name}: footprint must be (N >= 3, 2), got {fp.shape}")
        if not np.all(np.isfinite(fp)):
            raise ValueError(f"profile {self.name}: footprint must be finite")
        poly = Polygon(fp)
        if not (poly.area > 0.0 and shapely.is_valid(poly)):
            raise ValueError(f"profile {self.name}: footprint is not a valid polygon")
        if not poly.covers(Point(0.0, 0.0)):
            raise ValueError(f"profile {self.name}: footprint must contain base_link's origin")
        fp.setflags(write=False)
        object.__setattr__(self, "footprint", fp)
        object.__setattr__(self, "sonars", tuple(self.sonars))
        for name in ("wheel_base", "wheel_radius", "control_point_distance"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"profile {self.name}: {name} must be > 0, got {value!r}")
        try:
            self.limits  # noqa: B018 (validates the four limits)
        except ValueError as exc:
            raise ValueError(f"profile {self.name}: {exc}") from exc
        indices = [s.index for s in self.sonars]
        dup = sorted({i for i in indices if indices.count(i) > 1})
        if dup:
            raise ValueError(f"profile {self.name}: duplicate sonar indices {dup}")

    @property
    def limits(self) -> KinematicLimits:
        """The four speed and acceleration limits."""
        return KinematicLimits(self.v_max, self.w_max, self.a_max, self.alpha_max)

    def footprint_radius(self) -> float:
        """Distance from ``base_link``'s origin to the farthest footprint vertex [m]."""
        return float(np.max(np.hypot(self.footprint[:, 0], self.footprint[:, 1])))

    def sonar(self, index: int) -> SonarSpec:
        """The sonar numbered ``index`` on the belt (KeyError if none)."""
        for s in self.sonars:
            if s.index == index:
                return s
        raise KeyError(f"profile {self.name} has no sonar {index}")

    def face(self, name: str) -> tuple[SonarSpec, ...]:
        """The sonars of one face, in belt order."""
        return tuple(s for s in self.sonars if s.face == name)

    def faces(self) -> dict[str, tuple[int, ...]]:
        """Sonar indices per face, in belt order."""
        out: dict[str, list[int]] = {}
        for s in self.sonars:
            out.setdefault(s.face, []).append(s.index)
        return {k: tuple(v) for k, v in out.items()}


def hilare2_sonar_layout(
    length: float = 0.90, width: float = 0.75, margin: float = 0.05, corner_yaw: float = 0.0
) -> tuple[SonarSpec, ...]:
    """The digest §3.1 default ring (uncertain reconstruction of [K] Fig. B.1).

    Counting counter-clockwise seen from above: front 27…32, 1, 2 from right to left, left side
    3…10 front to rear, rear 11…18 left to right, right side 19…26 rear to front; eight evenly
    spaced sensors per face over the face length minus ``margin`` at both ends. ``corner_yaw``
    [rad] turns 3, 10, 19, 26 toward their corner.
    """
    hx, hy = length / 2.0, width / 2.0
    ys = np.linspace(-(hy - margin), hy - margin, 8)
    xs = np.linspace(hx - margin, -(hx - margin), 8)
    front = [27, 28, 29, 30, 31, 32, 1, 2]
    out: list[SonarSpec] = []
    for i, idx in enumerate(front):
        out.append(SonarSpec(idx, Pose2D(hx, float(ys[i]), 0.0), "front"))
    for i, idx in enumerate(range(3, 11)):
        out.append(SonarSpec(idx, Pose2D(float(xs[i]), hy, math.pi / 2.0), "left"))
    for i, idx in enumerate(range(11, 19)):
        out.append(SonarSpec(idx, Pose2D(-hx, float(-ys[i]), math.pi), "rear"))
    for i, idx in enumerate(range(19, 27)):
        out.append(SonarSpec(idx, Pose2D(float(-xs[i]), -hy, -math.pi / 2.0), "right"))
    if corner_yaw:
        turn = {3: corner_yaw, 10: -corner_yaw, 19: corner_yaw, 26: -corner_yaw}
        out = [
            _turned(s, turn[s.index])
            if s.index in turn
            else s
            for s in out
        ]
    return tuple(out)


def _turned(sonar: SonarSpec, yaw: float) -> SonarSpec:
    m = sonar.mount
    return dataclasses.replace(sonar, mount=Pose2D(m.x, m.y, m.theta + yaw))


# -- loading ----------------------------------------------------------------------------------

_TOP_KEYS = {
    "name", "extends", "description", "footprint", "wheel_base", "wheel_radius", "v_max",
    "w_max", "a_max", "alpha_max", "control_point_distance", "odometry", "laser", "sonar_model",
    "sonars",
}
_REQUIRED = (
    "footprint", "wheel_base", "wheel_radius", "v_max", "w_max", "a_max", "alpha_max",
    "control_point_distance",
)
_LASER_KEYS = {
    "x": "x", "y": "y", "yaw_deg": "yaw_deg", "angle_min_deg": "angle_min",
    "angle_max_deg": "angle_max", "angle_increment_deg": "angle_increment",
    "range_min": "range_min", "range_max": "range_max", "sigma": "sigma", "rate_hz": "rate_hz",
    "frame_id": "frame_id",
}
_SONAR_MODEL_KEYS = {
    "cone_half_angle_deg": "cone_half_angle", "rays_per_cone": "rays_per_cone",
    "range_min": "range_min", "range_max": "range_max", "noise_sigma": "noise_sigma",
    "noise_fraction": "noise_fraction", "specular_critical_angle_deg": "specular_critical_angle",
    "crosstalk": "crosstalk", "period": "period", "sound_speed": "sound_speed",
}
_ODOMETRY_KEYS = {
    "right_radius_error": "right_radius", "left_radius_error": "left_radius",
    "wheel_base_error": "wheel_base",
}
_SONAR_KEYS = {"index", "face", "x", "y", "yaw_deg"}
_MAX_EXTENDS = 8


def available_profiles() -> list[str]:
    """Names of the shipped profiles."""
    return sorted(p.stem for p in PROFILES_DIR.glob("*.yaml"))


def resolve_profile_path(source: Union[str, Path], relative_to: Optional[Path] = None) -> Path:
    """A profile file from a path or the name of a shipped profile (``"hilare2"``)."""
    path = Path(source)
    candidates = [path]
    if relative_to is not None and not path.is_absolute():
        candidates.insert(0, relative_to / path)
    for cand in candidates:
        if cand.is_file():
            return cand
    shipped = PROFILES_DIR / f"{source}.yaml"
    if path.suffix == "" and shipped.is_file():
        return shipped
    raise FileNotFoundError(
        f"no robot profile {str(source)!r} (shipped: {', '.join(available_profiles())})"
    )


def load_profile(source: ProfileSource) -> RobotProfile:
    """A profile from a shipped name (``"hilare2"``), a YAML path, or a loaded mapping.

    Raises:
        FileNotFoundError: no such file or shipped profile.
        ValueError: malformed content; the message names the file and the key.
    """
    if isinstance(source, Mapping):
        data = _merged(dict(source), "<dict>", None, 0)
        return profile_from_dict(data, origin="<dict>")
    path = resolve_profile_path(source)
    data = _merged(_read_yaml(path), str(path), path.parent, 0)
    return profile_from_dict(data, origin=str(path), default_name=path.stem)


def _read_yaml(path: Path) -> dict[str, Any]:
    with open(path, encoding="utf-8") as fh:
        try:
            data = yaml.safe_load(fh)
        except yaml.YAMLError as exc:
            raise ValueError(f"{path}: not valid YAML: {exc}") from exc
    if not isinstance(data, dict):
        raise ValueError(f"{path}: a profile must be a mapping, got {type(data).__name__}")
    return data


def _deep_merge(base: dict[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in over.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = _deep_merge(dict(out[key]), value)
        else:
            out[key] = value
    return out


def _merged(
    data: dict[str, Any], origin: str, folder: Optional[Path], depth: int
) -> dict[str, Any]:
    parent = data.get("extends")
    if parent is None:
        return data
    if depth >= _MAX_EXTENDS:
        raise ValueError(f"{origin}: 'extends' chain longer than {_MAX_EXTENDS} (a cycle?)")
    if not isinstance(parent, str):
        raise ValueError(f"{origin}: 'extends' must be a profile name or path, got {parent!r}")
    path = resolve_profile_path(parent, folder)
    base = _merged(_read_yaml(path), str(path), path.parent, depth + 1)
    base.pop("name", None)
    child = {k: v for k, v in data.items() if k != "extends"}
    return _deep_merge({k: v for k, v in base.items() if k != "extends"}, child)


def profile_from_dict(
    data: Mapping[str, Any], origin: str = "<dict>", default_name: str = "robot"
) -> RobotProfile:
    """A profile from the (already merged) mapping of a profile file."""
    unknown = sorted(set(map(str, data)) - _TOP_KEYS)
    if unknown:
        raise ValueError(
            f"{origin}: unknown key(s) {', '.join(unknown)}; allowed: "
            f"{', '.join(sorted(_TOP_KEYS))}"
        )
    missing = [k for k in _REQUIRED if k not in data]
    if missing:
        raise ValueError(f"{origin}: missing key(s) {', '.join(missing)}")
    name = str(data.get("name", default_name))
    label = f"{origin}: profile {name!r}"
    try:
        footprint = _points(data["footprint"], f"{label}: footprint")
        numbers = {k: _number(data[k], f"{label}: {k}") for k in _REQUIRED if k != "footprint"}
        laser = _laser(_section(data, "laser", label), f"{label}: laser")
        sonar_section = _section(data, "sonar_model", label)
        model = SonarModelSpec(**_fields(sonar_section, _SONAR_MODEL_KEYS, f"{label}: sonar_model"))
        odometry = OdometryErrors(
            **_fields(_section(data, "odometry", label), _ODOMETRY_KEYS, f"{label}: odometry")
        )
        sonars = _sonars(data.get("sonars") or [], f"{label}: sonars")
        return RobotProfile(
            name=name,
            footprint=footprint,
            laser=laser,
            sonars=sonars,
            sonar_model=model,
            odometry=odometry,
            description=str(data.get("description", "")),
            **numbers,
        )
    except ValueError as exc:
        msg = str(exc)
        if msg.startswith(origin):
            raise
        msg = msg.removeprefix(f"profile {name}: ")
        raise ValueError(f"{label}: {msg}") from exc


def _section(data: Mapping[str, Any], key: str, label: str) -> Mapping[str, Any]:
    value = data.get(key) or {}
    if not isinstance(value, Mapping):
        raise ValueError(f"{label}: {key!r} must be a mapping, got {type(value).__name__}")
    return value


def _number(value: Any, label: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{label} must be a number, got {value!r}")
    x = float(value)
    if math.isnan(x):
        raise ValueError(f"{label} must not be NaN")
    return x


def _points(value: Any, label: str) -> FloatArray:
    if not isinstance(value, (list, tuple)) or not all(
        isinstance(p, (list, tuple)) and len(p) == 2 for p in value
    ):
        raise ValueError(f"{label} must be a list of [x, y] pairs, got {value!r}")
    pts = np.array([[_number(c, label) for c in p] for p in value], dtype=np.float64)
    if not np.all(np.isfinite(pts)):
        raise ValueError(f"{label} must be finite")
    return pts.reshape(-1, 2)


def _fields(section: Mapping[str, Any], keys: Mapping[str, str], label: str) -> dict[str, Any]:
    unknown = sorted(set(map(str, section)) - set(keys))
    if unknown:
        raise ValueError(
            f"{label}: unknown key(s) {', '.join(unknown)}; allowed: {', '.join(sorted(keys))}"
        )
    out: dict[str, Any] = {}
    for key, value in section.items():
        attr = keys[key]
        if attr in ("crosstalk",):
            if not isinstance(value, bool):
                raise ValueError(f"{label}: {key} must be true or false, got {value!r}")
            out[attr] = value
        elif attr == "frame_id":
            out[attr] = str(value)
        elif attr == "rays_per_cone":
            if isinstance(value, bool) or not isinstance(value, int):
                raise ValueError(f"{label}: {key} must be an integer, got {value!r}")
            out[attr] = value
        else:
            x = _number(value, f"{label}: {key}")
            out[attr] = math.radians(x) if key.endswith("_deg") else x
    return out


def _laser(section: Mapping[str, Any], label: str) -> LaserSpec:
    values = _fields(section, _LASER_KEYS, label)
    mount = Pose2D(
        values.pop("x", 0.0), values.pop("y", 0.0), values.pop("yaw_deg", 0.0)
    )
    return LaserSpec(mount=mount, **values)


def _sonars(items: Any, label: str) -> tuple[SonarSpec, ...]:
    if not isinstance(items, list):
        raise ValueError(f"{label} must be a list, got {type(items).__name__}")
    out = []
    for j, item in enumerate(items):
        where = f"{label}[{j}]"
        if not isinstance(item, Mapping):
            raise ValueError(f"{where} must be a mapping, got {item!r}")
        unknown = sorted(set(map(str, item)) - _SONAR_KEYS)
        if unknown:
            raise ValueError(f"{where}: unknown key(s) {', '.join(unknown)}")
        for key in ("index", "face", "x", "y"):
            if key not in item:
                raise ValueError(f"{where}: missing {key!r}")
        index = item["index"]
        if isinstance(index, bool) or not isinstance(index, int):
            raise ValueError(f"{where}: index must be an integer, got {index!r}")
        mount = Pose2D(
            _number(item["x"], f"{where}: x"),
            _number(item["y"], f"{where}: y"),
            math.radians(_number(item.get("yaw_deg", 0.0), f"{where}: yaw_deg")),
        )
        out.append(SonarSpec(index=index, mount=mount, face=str(item["face"])))
    return tuple(out)


def footprint_points(profile: RobotProfile, pose: Pose2D) -> FloatArray:
    """The footprint vertices (N, 2) at ``pose`` (in the pose's parent frame)."""
    return pose.transform_points(profile.footprint)


def _check_ranges(what: str, range_min: float, range_max: float) -> None:
    if not (range_min >= 0.0 and range_max > range_min and math.isfinite(range_max)):
        raise ValueError(
            f"{what} ranges must satisfy 0 <= range_min < range_max < inf, got "
            f"{range_min}, {range_max}"
        )


__all__ = [
    "FACES",
    "LaserSpec",
    "RobotProfile",
    "SonarModelSpec",
    "SonarSpec",
    "available_profiles",
    "hilare2_sonar_layout",
    "load_profile",
    "profile_from_dict",
]
