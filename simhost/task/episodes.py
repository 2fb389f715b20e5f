"""Point-goal episodes: the `Episode` type and dataset files (sampling: `episode_sampling.py`).

Frames (Habitat is y-up, we are not). Positions are stored in OUR world frame — [x, y, z]
metres, x east, y north, z UP, z = 0 on the floor — not converted to Habitat's (x, y-up, z).
`start_rotation` is the quaternion [x, y, z, w] of a rotation by `start_yaw` about +z, i.e.
[0, 0, sin(yaw/2), cos(yaw/2)] (Habitat's is about +y); `start_yaw` [rad] is the heading of
the robot's forward axis, counter-clockwise from +x (Habitat's agents face −z at zero angle;
ours face +x). Every file says so in its top-level "mbcx" block.

File layout (JSON, or gzip-compressed JSON when the name ends in ".gz", like Habitat's):

    {"episodes": [{"episode_id": "...", "scene_id": "...",
                   "start_position": [x, y, z], "start_rotation": [qx, qy, qz, qw],
                   "goals": [{"position": [x, y, z], "radius": 0.2}],
                   "info": {"geodesic_distance": ..., "euclidean_distance": ...},
                   "mbcx": {"motor": "discrete"|"velocity", "scene_seed": int,
                            "start_yaw": rad}}, ...],
     "mbcx": {"schema": "mbcx-pointnav", "version": 1, "frame": "...", "units": "..."}}

The "mbcx" keys are our extras; everything else is Habitat's PointNav episode format. "motor" is the
motor kind whose grid the geodesic was measured on (`protocol.motors`; files written before the
rename call it "robot", and still read).
"""

from __future__ import annotations

import gzip
import json
import math
import os
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from protocol.angles import wrap_angle
from protocol.helpers.atomic_files import write_atomic
from protocol.motors import MOTORS

SCHEMA = "mbcx-pointnav"


FORMAT_VERSION = 1


ROUND_DECIMALS = 6  # metres and radians: 1 µm / 1 µrad, far below a 5 cm cell


QUAT_DECIMALS = 9


FRAME_NOTE = (
    "z-up world frame: positions are [x, y, z] in metres, x east, y north, z up, z = 0 on the "
    "floor (NOT Habitat's y-up); start_rotation is the quaternion [x, y, z, w] of a rotation "
    "by start_yaw about +z; start_yaw is the heading, counter-clockwise from +x"
)


UNITS_NOTE = "metres, radians"


# Keys Habitat's NavigationEpisode may carry that we accept on reading and ignore.
_HABITAT_OPTIONAL_KEYS = frozenset({"shortest_paths", "start_room", "scene_dataset_config",
                                    "additional_obj_config_paths"})


def yaw_to_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """[x, y, z, w] of a rotation by yaw [rad] about +z."""
    return (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))


def rounded(v: float) -> float:
    return round(float(v), ROUND_DECIMALS) + 0.0  # + 0.0 turns −0.0 into 0.0


def round_yaw(yaw: float) -> float:
    """Yaw [rad] rounded like every stored float yet still in (−π, π] (round(π) > π)."""
    y = rounded(wrap_angle(yaw))
    if y > math.pi:
        y = rounded(y - 2 * math.pi)
    elif y <= -math.pi:
        y = rounded(y + 2 * math.pi)
    return y


@dataclass(frozen=True)
class Episode:
    """One point-goal episode (our z-up world frame; see the module docstring)."""

    episode_id: str
    scene_id: str
    start_position: tuple[float, float, float]  # [m] robot base centre on the floor
    start_yaw: float  # [rad] heading, counter-clockwise from +x, in (−π, π]
    goal_position: tuple[float, float, float]  # [m]
    success_radius: float  # [m] goal radius (Habitat goals[0].radius)
    geodesic_length: float  # [m] shortest feasible path on the robot's inflated grid (the file's info.geodesic_distance, Habitat's name)
    euclidean_distance: float  # [m] straight line start → goal
    motor: str  # the motor kind whose grid the geodesic was measured on (the file's mbcx.motor)
    scene_seed: int  # the seed the scene was generated from

    def __post_init__(self) -> None:
        _check_str(self.episode_id, "episode_id")
        _check_str(self.scene_id, "scene_id")
        _check_vec(self.start_position, 3, "start_position")
        _check_vec(self.goal_position, 3, "goal_position")
        _check_number(self.start_yaw, "start_yaw")
        if not -math.pi < self.start_yaw <= math.pi:
            raise ValueError(
                f"start_yaw: expected a heading in (−π, π] rad, got {self.start_yaw}"
            )
        _check_positive(self.success_radius, "success_radius")
        _check_positive(self.geodesic_length, "geodesic_length")
        _check_positive(self.euclidean_distance, "euclidean_distance")
        straight = math.dist(self.start_position, self.goal_position)
        if abs(straight - self.euclidean_distance) > 1e-5:
            raise ValueError(
                f"euclidean_distance: {self.euclidean_distance} m does not match the positions "
                f"({straight:.6f} m apart)"
            )
        # 2 % slack: the grid geodesic's accuracy (geodesic.py).
        if self.geodesic_length < 0.98 * self.euclidean_distance:
            raise ValueError(
                f"geodesic_length (a file's info.geodesic_distance): {self.geodesic_length} m is shorter than the straight "
                f"line {self.euclidean_distance} m"
            )
        check_motor(self.motor, "motor")
        if not isinstance(self.scene_seed, int) or isinstance(self.scene_seed, bool):
            raise ValueError(f"scene_seed: expected an int, got {self.scene_seed!r}")

    @property
    def start_rotation(self) -> tuple[float, float, float, float]:
        """Quaternion [x, y, z, w] of the start heading about +z (Habitat's field)."""
        return yaw_to_quaternion(self.start_yaw)

    @property
    def start_xy(self) -> tuple[float, float]:
        return (self.start_position[0], self.start_position[1])

    @property
    def goal_xy(self) -> tuple[float, float]:
        return (self.goal_position[0], self.goal_position[1])




def episode_to_dict(ep: Episode) -> dict[str, Any]:
    """Habitat's PointNav episode fields plus our "mbcx" extras."""
    return {
        "episode_id": ep.episode_id,
        "scene_id": ep.scene_id,
        "start_position": [rounded(v) for v in ep.start_position],
        "start_rotation": [round(q, QUAT_DECIMALS) + 0.0 for q in ep.start_rotation],
        "goals": [{"position": [rounded(v) for v in ep.goal_position], "radius": rounded(ep.success_radius)}],
        "info": {
            "geodesic_distance": rounded(ep.geodesic_length),
            "euclidean_distance": rounded(ep.euclidean_distance),
        },
        "mbcx": {
            "motor": ep.motor,
            "scene_seed": ep.scene_seed,
            "start_yaw": round_yaw(ep.start_yaw),
        },
    }


def dataset_bytes(episodes: Sequence[Episode]) -> bytes:
    """The file's bytes: sorted keys, fixed rounding, one trailing newline; deterministic."""
    ids = [e.episode_id for e in episodes]
    if len(set(ids)) != len(ids):
        raise ValueError("episode_id: duplicate ids in the dataset")
    doc = {
        "episodes": [episode_to_dict(e) for e in episodes],
        "mbcx": {"schema": SCHEMA, "version": FORMAT_VERSION, "frame": FRAME_NOTE,
                 "units": UNITS_NOTE},
    }
    return (json.dumps(doc, sort_keys=True, indent=1, ensure_ascii=True, allow_nan=False)
            + "\n").encode("ascii")


def write_dataset(path: str | os.PathLike, episodes: Sequence[Episode]) -> None:
    """Write episodes atomically (temp file + rename); gzip (mtime 0) if the name ends .gz."""
    path = Path(path)
    data = dataset_bytes(episodes)
    if path.name.endswith(".gz"):
        data = gzip.compress(data, mtime=0)
    write_atomic(path, data)


def read_dataset(path: str | os.PathLike) -> list[Episode]:
    """Read and validate a dataset file; ValueError naming the first bad field."""
    path = Path(path)
    raw = path.read_bytes()
    if path.name.endswith(".gz"):
        try:
            raw = gzip.decompress(raw)
        except (OSError, EOFError, zlib.error) as exc:
            raise ValueError(f"{path}: not a gzip file ({exc or type(exc).__name__})") from None
    try:
        doc = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: not a JSON document ({exc})") from exc
    try:
        return episodes_from_document(doc)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None


def episodes_from_document(doc: Any) -> list[Episode]:
    """Validate a parsed dataset document and build its episodes."""
    if not isinstance(doc, dict):
        raise ValueError(f"dataset: expected a JSON object, got {type(doc).__name__}")
    meta = doc.get("mbcx")
    if not isinstance(meta, dict):
        raise ValueError("mbcx: expected the metadata object (schema, version, frame)")
    if meta.get("schema") != SCHEMA:
        raise ValueError(f"mbcx.schema: expected {SCHEMA!r}, got {meta.get('schema')!r}")
    if meta.get("version") != FORMAT_VERSION:
        raise ValueError(f"mbcx.version: expected {FORMAT_VERSION}, got {meta.get('version')!r}")
    eps = doc.get("episodes")
    if not isinstance(eps, list):
        raise ValueError("episodes: expected a list")
    out = [episode_from_dict(e, f"episodes[{k}]") for k, e in enumerate(eps)]
    seen: set[str] = set()
    for k, e in enumerate(out):
        if e.episode_id in seen:
            raise ValueError(f"episodes[{k}].episode_id: duplicate id {e.episode_id!r}")
        seen.add(e.episode_id)
    return out


def episode_from_dict(d: Any, where: str = "episode") -> Episode:
    """One episode from its file form; ValueError naming the field (e.g.
    "episodes[3].goals[0].radius")."""
    if not isinstance(d, dict):
        raise ValueError(f"{where}: expected an object, got {type(d).__name__}")
    required = {"episode_id", "scene_id", "start_position", "start_rotation", "goals", "info",
                "mbcx"}
    for key in sorted(required):
        if key not in d:
            raise ValueError(f"{where}.{key}: missing")
    unknown = set(d) - required - _HABITAT_OPTIONAL_KEYS
    if unknown:
        raise ValueError(f"{where}.{sorted(unknown)[0]}: unknown field")
    _check_str(d["episode_id"], f"{where}.episode_id")
    _check_str(d["scene_id"], f"{where}.scene_id")
    start = _check_vec(d["start_position"], 3, f"{where}.start_position")
    quat = _check_vec(d["start_rotation"], 4, f"{where}.start_rotation")
    goals = d["goals"]
    if not isinstance(goals, list) or len(goals) != 1:
        raise ValueError(f"{where}.goals: expected a list of exactly one goal (PointNav)")
    goal = goals[0]
    if not isinstance(goal, dict) or set(goal) != {"position", "radius"}:
        raise ValueError(f"{where}.goals[0]: expected an object with position and radius")
    goal_pos = _check_vec(goal["position"], 3, f"{where}.goals[0].position")
    radius = _check_positive(goal["radius"], f"{where}.goals[0].radius")
    info = d["info"]
    if not isinstance(info, dict):
        raise ValueError(f"{where}.info: expected an object")
    for key in ("geodesic_distance", "euclidean_distance"):
        if key not in info:
            raise ValueError(f"{where}.info.{key}: missing")
    geo = _check_positive(info["geodesic_distance"], f"{where}.info.geodesic_distance")
    euc = _check_positive(info["euclidean_distance"], f"{where}.info.euclidean_distance")
    extra = d["mbcx"]
    if not isinstance(extra, dict):
        raise ValueError(f"{where}.mbcx: expected an object")
    if "motor" not in extra and "robot" in extra:  # the key's name before the rename
        extra = {**{k: v for k, v in extra.items() if k != "robot"}, "motor": extra["robot"]}
    for key in ("motor", "scene_seed", "start_yaw"):
        if key not in extra:
            raise ValueError(f"{where}.mbcx.{key}: missing")
    check_motor(extra["motor"], f"{where}.mbcx.motor")
    seed = extra["scene_seed"]
    if not isinstance(seed, int) or isinstance(seed, bool):
        raise ValueError(f"{where}.mbcx.scene_seed: expected an int, got {seed!r}")
    yaw = _check_number(extra["start_yaw"], f"{where}.mbcx.start_yaw")
    if not -math.pi < yaw <= math.pi:
        raise ValueError(f"{where}.mbcx.start_yaw: expected (−π, π] rad, got {yaw}")
    expected_q = yaw_to_quaternion(yaw)
    if max(abs(a - b) for a, b in zip(quat, expected_q)) > 1e-6:
        raise ValueError(
            f"{where}.start_rotation: expected the rotation by start_yaw about +z "
            f"{[round(q, 9) for q in expected_q]}, got {list(quat)}"
        )
    try:
        return Episode(
            episode_id=d["episode_id"],
            scene_id=d["scene_id"],
            start_position=start,
            start_yaw=yaw,
            goal_position=goal_pos,
            success_radius=radius,
            geodesic_length=geo,
            euclidean_distance=euc,
            motor=extra["motor"],
            scene_seed=seed,
        )
    except ValueError as exc:
        raise ValueError(f"{where}.{exc}") from exc


def check_motor(motor: Any, name: str) -> None:
    """A motor kind this process knows (`protocol.motors`)."""
    if motor not in MOTORS:
        raise ValueError(f"{name}: expected one of {list(MOTORS.names())}, got {motor!r}")


def _check_str(v: Any, name: str) -> str:
    if not isinstance(v, str) or not v:
        raise ValueError(f"{name}: expected a non-empty string, got {v!r}")
    return v


def _check_number(v: Any, name: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ValueError(f"{name}: expected a finite number, got {v!r}")
    return float(v)


def _check_positive(v: Any, name: str) -> float:
    x = _check_number(v, name)
    if not x > 0:
        raise ValueError(f"{name}: expected > 0, got {v!r}")
    return x


def _check_vec(v: Any, n: int, name: str) -> tuple[float, ...]:
    if not isinstance(v, (list, tuple)) or len(v) != n:
        raise ValueError(f"{name}: expected {n} numbers, got {v!r}")
    return tuple(_check_number(x, f"{name}[{k}]") for k, x in enumerate(v))
