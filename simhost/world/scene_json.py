"""The scene file format (`mbcx.scene`, version 1): a scene to JSON and back, with an error naming the
field for a file it cannot use."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from protocol.helpers.atomic_files import write_json
from simhost.world.scene_model import Box, Cylinder, Scene, Solid, Texture


# {"format": "mbcx.scene", "version": 1, "scene_id": "my_flat", "seed": 0,
#  "bounds": [x_min, y_min, x_max, y_max], "wall_height": 2.5,
#  "floor_texture": {"kind": "wood", "colors": [[170, 120, 70], [110, 70, 35]], "scale": 1.0, "seed": 0},
#  "walls": [{"type": "wall", "start": [x, y], "end": [x, y], "thickness": 0.1}, ...],
#  "obstacles": [{"type": "box", "center": [x, y, z], "half_extents": [hx, hy, hz], "yaw": 0.0},
#                {"type": "cylinder", "center": [x, y, z], "radius": r, "half_height": hz,
#                 "movable": true, "mass": 2.0}, ...],
#  "mesh_path": null, "metadata": {}}
#
# Units: metres, radians, kg. "type": "wall" is a shorthand (a box from start to end, standing
# on the floor, `height` defaulting to wall_height); saving always writes plain boxes.
# Textures are optional everywhere (default: solid grey; patterned surfaces help the vision).

SCENE_FORMAT = "mbcx.scene"
SCENE_FORMAT_VERSION = 1

_SCENE_KEYS = {"format", "version", "scene_id", "seed", "bounds", "wall_height", "floor_texture",
               "walls", "obstacles", "mesh_path", "metadata"}
_TEXTURE_KEYS = {"kind", "colors", "scale", "seed"}
_BOX_KEYS = {"type", "center", "half_extents", "yaw", "texture", "movable", "mass", "name"}
_CYL_KEYS = {"type", "center", "radius", "half_height", "texture", "movable", "mass", "name"}
_WALL_KEYS = {"type", "start", "end", "thickness", "height", "texture", "name"}
_TEXTURE_KINDS = ("solid", "checker", "stripes", "bricks", "noise", "dots", "gradient", "wood")


def _texture_json(t: Texture) -> dict[str, Any]:
    return {"kind": t.kind, "colors": [list(c) for c in t.colors], "scale": t.scale, "seed": t.seed}


def _solid_json(s: Solid) -> dict[str, Any]:
    common = {"texture": _texture_json(s.texture), "movable": s.movable, "mass": s.mass, "name": s.name}
    if isinstance(s, Box):
        return {"type": "box", "center": list(s.center), "half_extents": list(s.half_extents), "yaw": s.yaw, **common}
    return {"type": "cylinder", "center": list(s.center), "radius": s.radius, "half_height": s.half_height, **common}


def scene_to_json(scene: Scene) -> dict[str, Any]:
    """The scene as a JSON-ready dict (see the format comment above)."""
    return {
        "format": SCENE_FORMAT,
        "version": SCENE_FORMAT_VERSION,
        "scene_id": scene.scene_id,
        "seed": scene.seed,
        "bounds": list(scene.bounds),
        "wall_height": scene.wall_height,
        "floor_texture": _texture_json(scene.floor_texture),
        "walls": [_solid_json(w) for w in scene.walls],
        "obstacles": [_solid_json(o) for o in scene.obstacles],
        "mesh_path": scene.mesh_path,
        "metadata": scene.metadata,
    }


def save_scene_json(scene: Scene, path: str | Path) -> None:
    """Write `scene_to_json(scene)` to `path` (indented, UTF-8, atomically)."""
    write_json(path, scene_to_json(scene))


def _check_keys(d: Any, allowed: set[str], where: str) -> dict[str, Any]:
    if not isinstance(d, dict):
        raise ValueError(f"{where}: expected an object, got {type(d).__name__}")
    unknown = sorted(set(d) - allowed)
    if unknown:
        raise ValueError(f"{where}: unknown field(s) {unknown}; allowed {sorted(allowed)}")
    return d


def _number(d: dict[str, Any], key: str, where: str, default: float | None = None,
            positive: bool = False, nonnegative: bool = False) -> float:
    if key not in d:
        if default is None:
            raise ValueError(f"{where}.{key}: missing")
        return default
    v = d[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
        raise ValueError(f"{where}.{key}: expected a finite number, got {v!r}")
    if positive and v <= 0:
        raise ValueError(f"{where}.{key}: expected > 0, got {v!r}")
    if nonnegative and v < 0:
        raise ValueError(f"{where}.{key}: expected >= 0, got {v!r}")
    return float(v)


def _vector(d: dict[str, Any], key: str, where: str, n: int, positive: bool = False) -> tuple[float, ...]:
    if key not in d:
        raise ValueError(f"{where}.{key}: missing")
    v = d[key]
    if not isinstance(v, (list, tuple)) or len(v) != n:
        raise ValueError(f"{where}.{key}: expected a list of {n} numbers, got {v!r}")
    return tuple(_number({key: x}, key, where, positive=positive) for x in v)


def _texture_from(d: Any, where: str) -> Texture:
    d = _check_keys(d, _TEXTURE_KEYS, where)
    kind = d.get("kind")
    if kind not in _TEXTURE_KINDS:
        raise ValueError(f"{where}.kind: expected one of {list(_TEXTURE_KINDS)}, got {kind!r}")
    colors = d.get("colors")
    if not isinstance(colors, list) or not colors:
        raise ValueError(f"{where}.colors: expected a non-empty list of [r, g, b], got {colors!r}")
    rgb = []
    for i, c in enumerate(colors):
        if (not isinstance(c, (list, tuple)) or len(c) != 3
                or not all(isinstance(x, int) and not isinstance(x, bool) and 0 <= x <= 255 for x in c)):
            raise ValueError(f"{where}.colors[{i}]: expected [r, g, b] integers 0-255, got {c!r}")
        rgb.append((int(c[0]), int(c[1]), int(c[2])))
    seed = d.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise ValueError(f"{where}.seed: expected an integer, got {seed!r}")
    return Texture(kind=kind, colors=tuple(rgb), scale=_number(d, "scale", where, 0.5, positive=True), seed=seed)


def _common_from(d: dict[str, Any], where: str) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if "texture" in d:
        out["texture"] = _texture_from(d["texture"], f"{where}.texture")
    if "name" in d:
        if not isinstance(d["name"], str):
            raise ValueError(f"{where}.name: expected a string, got {d['name']!r}")
        out["name"] = d["name"]
    return out


def _solid_from(d: Any, where: str, wall_height: float) -> Solid:
    if not isinstance(d, dict):
        raise ValueError(f"{where}: expected an object, got {type(d).__name__}")
    kind = d.get("type")
    if kind == "wall":
        _check_keys(d, _WALL_KEYS, where)
        (x0, y0), (x1, y1) = _vector(d, "start", where, 2), _vector(d, "end", where, 2)
        length = float(np.hypot(x1 - x0, y1 - y0))
        if length <= 0:
            raise ValueError(f"{where}.end: expected a point different from start, got {[x1, y1]!r}")
        t = _number(d, "thickness", where, 0.1, positive=True)
        h = _number(d, "height", where, wall_height, positive=True)
        return Box(center=((x0 + x1) / 2, (y0 + y1) / 2, h / 2), half_extents=(length / 2, t / 2, h / 2),
                   yaw=float(np.arctan2(y1 - y0, x1 - x0)), **_common_from(d, where))
    if kind not in ("box", "cylinder"):
        raise ValueError(f"{where}.type: expected 'box', 'cylinder' or 'wall', got {kind!r}")
    _check_keys(d, _BOX_KEYS if kind == "box" else _CYL_KEYS, where)
    movable = d.get("movable", False)
    if not isinstance(movable, bool):
        raise ValueError(f"{where}.movable: expected true or false, got {movable!r}")
    mass = _number(d, "mass", where, 0.0, nonnegative=True)
    if movable and mass <= 0:
        raise ValueError(f"{where}.mass: a movable solid needs mass > 0, got {mass!r}")
    common = dict(movable=movable, mass=mass, **_common_from(d, where))
    center = _vector(d, "center", where, 3)
    if kind == "box":
        return Box(center=center, half_extents=_vector(d, "half_extents", where, 3, positive=True),  # type: ignore[arg-type]
                   yaw=_number(d, "yaw", where, 0.0), **common)
    return Cylinder(center=center, radius=_number(d, "radius", where, positive=True),  # type: ignore[arg-type]
                    half_height=_number(d, "half_height", where, positive=True), **common)


def scene_from_json(source: dict[str, Any] | str | Path) -> Scene:
    """A Scene from a dict (as `scene_to_json` makes) or a JSON file path.

    Raises ValueError naming the bad field, e.g. "obstacles[2].radius: expected > 0, got -1".
    A relative mesh_path is resolved against the JSON file's directory.
    """
    if isinstance(source, (str, Path)):
        path = Path(source)
        try:
            d = json.loads(path.read_text(encoding="utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as e:
            raise ValueError(f"{path}: not valid JSON ({e})") from e
        try:
            return _scene_from_dict(d, path.parent)
        except ValueError as e:
            raise ValueError(f"{path}: {e}") from None
    return _scene_from_dict(source, None)


def _scene_from_dict(d: Any, base: Path | None) -> Scene:
    d = _check_keys(d, _SCENE_KEYS, "scene")
    if d.get("format", SCENE_FORMAT) != SCENE_FORMAT:
        raise ValueError(f"scene.format: expected {SCENE_FORMAT!r}, got {d.get('format')!r}")
    if d.get("version", SCENE_FORMAT_VERSION) != SCENE_FORMAT_VERSION:
        raise ValueError(f"scene.version: expected {SCENE_FORMAT_VERSION}, got {d.get('version')!r}")
    scene_id = d.get("scene_id")
    if not isinstance(scene_id, str) or not scene_id:
        raise ValueError(f"scene.scene_id: expected a non-empty string, got {scene_id!r}")
    seed = d.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise ValueError(f"scene.seed: expected an integer, got {seed!r}")
    bounds = _vector(d, "bounds", "scene", 4)
    if not (bounds[0] < bounds[2] and bounds[1] < bounds[3]):
        raise ValueError(f"scene.bounds: expected [x_min, y_min, x_max, y_max] with min < max, got {list(bounds)}")
    wall_height = _number(d, "wall_height", "scene", 2.5, positive=True)
    floor = _texture_from(d["floor_texture"], "scene.floor_texture") if "floor_texture" in d else Texture("solid", ((128, 128, 128),))
    lists = {}
    for key in ("walls", "obstacles"):
        items = d.get(key, [])
        if not isinstance(items, list):
            raise ValueError(f"scene.{key}: expected a list, got {type(items).__name__}")
        lists[key] = tuple(_solid_from(x, f"{key}[{i}]", wall_height) for i, x in enumerate(items))
    bad_walls = [i for i, w in enumerate(lists["walls"]) if not isinstance(w, Box)]
    if bad_walls:
        raise ValueError(f"walls[{bad_walls[0]}].type: walls must be boxes or 'wall', got a cylinder")
    mesh_path = d.get("mesh_path")
    if mesh_path is not None:
        if not isinstance(mesh_path, str) or not mesh_path.lower().endswith((".urdf", ".obj")):
            raise ValueError(f"scene.mesh_path: expected a .urdf or .obj path or null, got {mesh_path!r}")
        if base is not None and not Path(mesh_path).is_absolute():
            mesh_path = str(base / mesh_path)
    metadata = d.get("metadata", {})
    if not isinstance(metadata, dict):
        raise ValueError(f"scene.metadata: expected an object, got {type(metadata).__name__}")
    return Scene(scene_id=scene_id, seed=seed, bounds=bounds, floor_texture=floor,  # type: ignore[arg-type]
                 wall_height=wall_height, walls=lists["walls"], obstacles=lists["obstacles"],  # type: ignore[arg-type]
                 mesh_path=mesh_path, metadata=metadata)
