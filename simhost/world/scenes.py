"""Procedural indoor scenes, deterministic per seed, plus a few designed scenes for tests.

`generate_scene(seed, kind)` lays out a rectangular floor of 6-14 m per side, cuts it into
2-5 rooms (binary space partition, or rooms either side of a corridor), puts a doorway
(0.9-1.4 m wide, so both robots pass) in every cutting wall, and furnishes the rooms with
boxes, cylinders, L-shaped counters, tables on four legs (the small velocity robot, ~0.1 m
tall, drives under them; the 1.5 m discrete robot cannot) and movable chairs. The "house" kind
is an open-plan home like the paper's iGibson scenes: 10-16 m a side, 3-5 large rooms joined
by 1.5-3 m openings, the furniture along the walls, and chairs (3-7 kg) and cardboard boxes
(1-5 kg) on the floor that the velocity robot pushes. Every surface
gets a procedural texture (`textures.py`). Afterwards free space is checked for both robots
(footprints rasterised, inflated by the robot radius, one connected component) and
furniture is dropped, last placed first, until it is.

How the doorways keep the rooms connected: every cut adds a door between its two sides,
and later cuts avoid the doors already on a region's boundary, so a door never ends up
split between two rooms.

World frame: x east, y north, z up, metres; the floor is at z = 0.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import cv2
import numpy as np

from simhost.world.scene_model import Box, Cylinder, Scene, Solid, Texture
from simhost.world.textures import sample_texture

SceneKind = Literal["rooms", "corridor", "open", "mixed", "house"]
DesignedName = Literal["empty_room", "one_wall", "obstacle_between"]

_EPS = 1e-6


@dataclass(frozen=True)
class SceneSettings:
    """Knobs of the generator. Ranges are (low, high), drawn uniformly."""

    side: tuple[float, float] = (6.0, 14.0)  # [m] floor side length
    rooms: tuple[int, int] = (2, 5)  # number of rooms, inclusive (corridor kind: + the corridor)
    wall_thickness: float = 0.1  # [m]
    wall_height: float = 2.5  # [m]
    door_width: tuple[float, float] = (0.9, 1.4)  # [m] ≥ 0.8 so both robots pass
    open_door_width: tuple[float, float] = (2.0, 3.0)  # [m] the wide opening of "open" scenes
    door_height: float = 2.1  # [m] underside of the lintel above a doorway
    min_room_side: float = 2.2  # [m]
    corridor_width: tuple[float, float] = (1.2, 1.8)  # [m]
    furniture_density: float = 0.12  # [pieces / m²] mean, per room
    max_furniture_per_room: int = 9
    clearance: float = 0.5  # [m] gap kept between furniture pieces, and to walls unless flush
    door_keepout: float = 0.9  # [m] furniture-free depth either side of a doorway
    check_resolution: float = 0.05  # [m] grid cell for the navigability check
    robots: tuple[tuple[float, float], ...] = ((0.1, 1.5), (0.08385, 0.11))  # [m] (radius, height)
    min_pocket_area: float = 0.25  # [m²] free pockets smaller than this are ignored by the check
    # the "house" kind (open plan, like the paper's iGibson homes): calibrated with A1, docs/house-set.md
    house_side: tuple[float, float] = (9.0, 11.0)  # [m] floor side length (500 frames reach ~10.5 m)
    house_rooms: tuple[int, int] = (3, 4)  # living room, kitchen, bedrooms: inclusive
    house_min_room_side: float = 3.5  # [m]
    house_opening_width: tuple[float, float] = (2.0, 3.0)  # [m] wide openings, not doors
    house_opening_spacing: float = 2.5  # [m] an inner wall of length L has up to L // this openings (≥ 1)
    house_open_wall: float = 0.8  # probability that an inner wall is left out (two rooms as one open space)
    house_furniture_density: float = 0.1  # [pieces / m²] fixed furniture, all along the walls
    house_movable_density: float = 0.05  # [objects / m²] chairs and boxes, anywhere on the floor
    house_max_movables_per_room: int = 5
    chair_mass: tuple[float, float] = (3.0, 7.0)  # [kg] a wooden or plastic chair
    carton_mass: tuple[float, float] = (1.0, 5.0)  # [kg] a packed cardboard box


# ---------------------------------------------------------------- layout (plain geometry)


@dataclass(frozen=True)
class _Rect:
    x0: float
    y0: float
    x1: float
    y1: float

    @property
    def w(self) -> float:
        return self.x1 - self.x0

    @property
    def h(self) -> float:
        return self.y1 - self.y0

    def contains(self, x: float, y: float) -> bool:
        return self.x0 - _EPS <= x <= self.x1 + _EPS and self.y0 - _EPS <= y <= self.y1 + _EPS


@dataclass
class _WallLine:
    """A straight wall along one line. axis "x": runs along x at y = coord; "y": along y at
    x = coord. Doors are (lo, hi) intervals along the run."""

    axis: Literal["x", "y"]
    coord: float
    lo: float
    hi: float
    outer: bool = False
    doors: list[tuple[float, float]] = field(default_factory=list)


@dataclass
class _Layout:
    bounds: _Rect
    rooms: list[_Rect]
    walls: list[_WallLine]


def _doors_near(walls: list[_WallLine], axis: str, coord: float, at: float, margin: float) -> bool:
    """Whether a wall running along `axis` at `coord` has a door within `margin` of `at`."""
    for w in walls:
        if w.axis == axis and abs(w.coord - coord) < _EPS and w.lo - _EPS <= at <= w.hi + _EPS:
            if any(lo - margin <= at <= hi + margin for lo, hi in w.doors):
                return True
    return False


def _pick_cut(
    rng: np.random.Generator, r: _Rect, walls: list[_WallLine], axis: str, s: SceneSettings
) -> float | None:
    """A coordinate for a new wall across `r` (axis "x": wall along x at y = c), at least
    min_room_side from the edges and clear of doors on the two walls it ends on."""
    lo, hi = (r.y0, r.y1) if axis == "x" else (r.x0, r.x1)
    a, b = lo + s.min_room_side, hi - s.min_room_side
    if b <= a:
        return None
    end_axis = "y" if axis == "x" else "x"
    ends = (r.x0, r.x1) if axis == "x" else (r.y0, r.y1)
    margin = s.wall_thickness / 2 + 0.15
    for _ in range(30):
        c = round(float(rng.uniform(a, b)), 2)
        if not any(_doors_near(walls, end_axis, e, c, margin) for e in ends):
            return c
    return None


def _add_door(rng: np.random.Generator, wall: _WallLine, lo: float, hi: float, width: tuple[float, float]) -> None:
    """Put one doorway on `wall` inside [lo, hi], 0.3 m clear of the span's ends."""
    span = hi - lo - 0.6
    w = min(float(rng.uniform(*width)), span)
    if w < 0.8:
        return
    start = round(float(rng.uniform(lo + 0.3, max(lo + 0.3, hi - 0.3 - w))), 2)  # max: rounding when w = span
    wall.doors.append((start, round(start + w, 2)))


def _split(r: _Rect, axis: str, c: float) -> tuple[_Rect, _Rect]:
    if axis == "x":
        return _Rect(r.x0, r.y0, r.x1, c), _Rect(r.x0, c, r.x1, r.y1)
    return _Rect(r.x0, r.y0, c, r.y1), _Rect(c, r.y0, r.x1, r.y1)


def _outer_walls(b: _Rect) -> list[_WallLine]:
    return [
        _WallLine("x", b.y0, b.x0, b.x1, outer=True),
        _WallLine("x", b.y1, b.x0, b.x1, outer=True),
        _WallLine("y", b.x0, b.y0, b.y1, outer=True),
        _WallLine("y", b.x1, b.y0, b.y1, outer=True),
    ]


def _bsp_rooms(
    rng: np.random.Generator, layout: _Layout, regions: list[_Rect], target: int,
    s: SceneSettings, door_width: tuple[float, float],
    axis_for: Callable[[_Rect], str] | None = None,
) -> list[_Rect]:
    """Cut the largest cuttable region until there are `target` regions; a door per cut."""
    regions = list(regions)
    while len(regions) < target:
        order = sorted(range(len(regions)), key=lambda i: -regions[i].w * regions[i].h)
        for i in order:
            r = regions[i]
            if axis_for is not None:
                axes = [axis_for(r)]
            else:  # cut across the longer side, mostly
                longer = "y" if r.w >= r.h else "x"
                other = "x" if longer == "y" else "y"
                axes = [longer, other] if rng.random() < 0.8 else [other, longer]
            cut = None
            for axis in axes:
                c = _pick_cut(rng, r, layout.walls, axis, s)
                if c is not None:
                    cut = (axis, c)
                    break
            if cut is None:
                continue
            axis, c = cut
            lo, hi = (r.x0, r.x1) if axis == "x" else (r.y0, r.y1)
            wall = _WallLine(axis, c, lo, hi)
            _add_door(rng, wall, lo, hi, door_width)
            layout.walls.append(wall)
            regions[i : i + 1] = list(_split(r, axis, c))
            break
        else:
            break  # nothing left to cut
    return regions


def _layout_rooms(rng: np.random.Generator, b: _Rect, s: SceneSettings, wide: bool) -> _Layout:
    layout = _Layout(b, [], _outer_walls(b))
    target = 2 if wide else int(rng.integers(s.rooms[0], s.rooms[1] + 1))
    width = s.open_door_width if wide else s.door_width
    layout.rooms = _bsp_rooms(rng, layout, [b], target, s, width)
    return layout


def _layout_corridor(rng: np.random.Generator, b: _Rect, s: SceneSettings) -> _Layout:
    """A corridor across the middle of the longer side, rooms on both sides, each room with a
    door onto the corridor."""
    layout = _Layout(b, [], _outer_walls(b))
    along = "x" if b.w >= b.h else "y"  # the corridor runs along this axis
    lo, hi = (b.y0, b.y1) if along == "x" else (b.x0, b.x1)
    cw = float(rng.uniform(*s.corridor_width))
    c0 = round(float(rng.uniform(lo + s.min_room_side, hi - s.min_room_side - cw)), 2)
    c1 = round(c0 + cw, 2)
    run = (b.x0, b.x1) if along == "x" else (b.y0, b.y1)
    w0, w1 = _WallLine(along, c0, *run), _WallLine(along, c1, *run)
    layout.walls += [w0, w1]
    side_a, rest = _split(b, along, c0)
    corridor, side_b = _split(rest, along, c1)
    n_rooms = int(rng.integers(s.rooms[0], s.rooms[1] + 1))
    n_a = max(1, n_rooms // 2)
    n_b = max(1, n_rooms - n_a)
    cross = "y" if along == "x" else "x"
    rooms_a = _bsp_rooms(rng, layout, [side_a], n_a, s, s.door_width, axis_for=lambda r: cross)
    rooms_b = _bsp_rooms(rng, layout, [side_b], n_b, s, s.door_width, axis_for=lambda r: cross)
    for room, wall in [(r, w0) for r in rooms_a] + [(r, w1) for r in rooms_b]:
        rlo, rhi = (room.x0, room.x1) if along == "x" else (room.y0, room.y1)
        _add_door(rng, wall, rlo, rhi, s.door_width)
    layout.rooms = rooms_a + [corridor] + rooms_b
    return layout


def _junctions(wall: _WallLine, walls: list[_WallLine]) -> list[float]:
    """Where other walls end on `wall` (T-junctions), along its run."""
    return [o.coord for o in walls if o is not wall and o.axis != wall.axis
            and any(abs(end - wall.coord) < _EPS for end in (o.lo, o.hi)) and wall.lo - _EPS <= o.coord <= wall.hi + _EPS]


def _layout_house(rng: np.random.Generator, b: _Rect, s: SceneSettings) -> _Layout:
    """Large rooms by binary partition, each cut with a wide opening (`house_opening_width`), and more
    on long walls (one per `house_opening_spacing` of wall, 0.5 m of wall at least between them); some
    cuts are left without a wall (`house_open_wall`: open plan, e.g. living room and kitchen), but a
    house keeps one wall inside."""
    layout = _Layout(b, [], _outer_walls(b))
    target = int(rng.integers(s.house_rooms[0], s.house_rooms[1] + 1))
    cuts = replace(s, min_room_side=s.house_min_room_side)
    layout.rooms = _bsp_rooms(rng, layout, [b], target, cuts, s.house_opening_width)
    inner = [w for w in layout.walls if not w.outer]
    kept = [w for w in inner if rng.random() >= s.house_open_wall]
    shortest = sorted(inner, key=lambda w: w.hi - w.lo)[:1]  # a house keeps a wall inside: a bedroom's
    layout.walls = [w for w in layout.walls if w.outer] + (kept or shortest)
    margin = s.wall_thickness / 2 + 0.15
    for wall in layout.walls:
        if wall.outer or not wall.doors:
            continue
        for _ in range(int((wall.hi - wall.lo) // s.house_opening_spacing) - 1):
            ends = sorted([wall.lo, wall.hi] + [x for d in wall.doors for x in d])
            gaps = [(a + (0.2 if a > wall.lo else 0.0), b - (0.2 if b < wall.hi else 0.0))
                    for a, b in zip(ends[::2], ends[1::2])]  # the solid runs, 0.5 m kept beside openings
            lo, hi = max(gaps, key=lambda g: g[1] - g[0])
            trial = _WallLine(wall.axis, wall.coord, wall.lo, wall.hi)
            _add_door(rng, trial, lo, hi, s.house_opening_width)
            if (trial.doors and trial.doors[0][1] - trial.doors[0][0] >= s.house_opening_width[0] - 0.01
                    and not any(trial.doors[0][0] - margin <= j <= trial.doors[0][1] + margin
                                for j in _junctions(wall, layout.walls))):
                wall.doors.append(trial.doors[0])
                wall.doors.sort()
    return layout


# ---------------------------------------------------------------- walls → boxes


def _wall_pieces(wall: _WallLine, walls: list[_WallLine]) -> list[tuple[float, float]]:
    """Solid intervals of `wall` between its doors, cut at T-junctions so each piece faces one
    room per side."""
    cuts = {wall.lo, wall.hi}
    for other in walls:
        if other is wall or other.axis == wall.axis:
            continue
        for end in (other.lo, other.hi):
            if abs(end - wall.coord) < _EPS and wall.lo + _EPS < other.coord < wall.hi - _EPS:
                cuts.add(other.coord)
    for lo, hi in wall.doors:
        cuts.update((lo, hi))
    points = sorted(cuts)
    pieces = []
    for a, b in zip(points[:-1], points[1:]):
        mid = (a + b) / 2
        if b - a > _EPS and not any(lo <= mid <= hi for lo, hi in wall.doors):
            pieces.append((a, b))
    return pieces


def _room_at(rooms: list[_Rect], x: float, y: float) -> int | None:
    for i, r in enumerate(rooms):
        if r.contains(x, y):
            return i
    return None


def _line_box(axis: str, coord: float, a: float, b: float, offset: float, thick: float,
              z0: float, z1: float, tex: Texture, name: str) -> Box:
    """A box along a wall line from a to b, centred `offset` off the line, `thick` thick."""
    mid, half = (a + b) / 2, (b - a) / 2
    if axis == "x":
        center, he = (mid, coord + offset, (z0 + z1) / 2), (half, thick / 2, (z1 - z0) / 2)
    else:
        center, he = (coord + offset, mid, (z0 + z1) / 2), (thick / 2, half, (z1 - z0) / 2)
    return Box(center=_r3(center), half_extents=_r3(he), texture=tex, name=name)


def _walls_to_boxes(layout: _Layout, room_tex: list[Texture], s: SceneSettings) -> list[Box]:
    """Outer walls: one box, textured as the room inside. Inner walls: two half-thickness
    boxes, each textured as the room it faces. A lintel box over every doorway."""
    t, h = s.wall_thickness, s.wall_height
    boxes: list[Box] = []
    for wall in layout.walls:
        pieces = _wall_pieces(wall, layout.walls)
        for k, (a, b) in enumerate(pieces):
            mid = (a + b) / 2
            sides = []
            for sign in (-1.0, 1.0):
                px, py = (mid, wall.coord + sign * t) if wall.axis == "x" else (wall.coord + sign * t, mid)
                sides.append(_room_at(layout.rooms, px, py))
            if wall.outer:
                room = sides[0] if sides[0] is not None else sides[1]
                ea = a - t / 2 if abs(a - wall.lo) < _EPS else a  # close the corners
                eb = b + t / 2 if abs(b - wall.hi) < _EPS else b
                boxes.append(_line_box(wall.axis, wall.coord, ea, eb, 0.0, t, 0.0, h,
                                       room_tex[room or 0], f"wall_{len(boxes)}"))
                continue
            for sign, room in zip((-1.0, 1.0), sides):
                boxes.append(_line_box(wall.axis, wall.coord, a, b, sign * t / 4, t / 2, 0.0, h,
                                       room_tex[room or 0], f"wall_{len(boxes)}"))
        for lo, hi in wall.doors:
            mid = (lo + hi) / 2
            px, py = (mid, wall.coord + t) if wall.axis == "x" else (wall.coord + t, mid)
            room = _room_at(layout.rooms, px, py)
            boxes.append(_line_box(wall.axis, wall.coord, lo, hi, 0.0, t, s.door_height, h,
                                   room_tex[room or 0], f"lintel_{len(boxes)}"))
    return boxes


def _r3(v: tuple[float, float, float]) -> tuple[float, float, float]:
    """Round to 0.1 mm: readable JSON, exact round trips."""
    return (round(float(v[0]), 4), round(float(v[1]), 4), round(float(v[2]), 4))


# ---------------------------------------------------------------- furniture


@dataclass(frozen=True)
class _Piece:
    solids: tuple[Solid, ...]
    aabb: _Rect  # footprint bounding box, world frame


def _aabb_of(solids: tuple[Solid, ...]) -> _Rect:
    xs, ys = [], []
    for sol in solids:
        if isinstance(sol, Box):
            fp = sol.footprint()
            xs += list(fp[:, 0])
            ys += list(fp[:, 1])
        else:
            xs += [sol.center[0] - sol.radius, sol.center[0] + sol.radius]
            ys += [sol.center[1] - sol.radius, sol.center[1] + sol.radius]
    return _Rect(min(xs), min(ys), max(xs), max(ys))


def _make_piece(rng: np.random.Generator, kind: str, x: float, y: float, yaw: float, n: int) -> tuple[Solid, ...]:
    """One piece of furniture centred at (x, y). `n` numbers the names."""
    tex = sample_texture(rng, "furniture")
    c, s_ = np.cos(yaw), np.sin(yaw)

    def at(dx: float, dy: float) -> tuple[float, float]:
        return (x + c * dx - s_ * dy, y + s_ * dx + c * dy)

    if kind == "box":  # cabinet, sofa, bed, shelf
        hx, hy = rng.uniform(0.2, 1.0), rng.uniform(0.2, 0.5)
        hz = rng.choice([rng.uniform(0.2, 0.45), rng.uniform(0.45, 1.0)])
        return (Box(_r3((x, y, hz)), _r3((hx, hy, hz)), round(yaw, 4), tex, name=f"box_{n}"),)
    if kind == "cylinder":  # pillar, bin, pot
        r, hz = rng.uniform(0.12, 0.4), rng.uniform(0.2, 0.7)
        return (Cylinder(_r3((x, y, hz)), round(float(r), 4), round(float(hz), 4), tex, name=f"cyl_{n}"),)
    if kind == "lshape":  # counter / corner desk: two boxes sharing a corner
        a_len, b_len = rng.uniform(0.6, 1.0), rng.uniform(0.5, 0.9)
        d, hz = rng.uniform(0.2, 0.3), rng.uniform(0.35, 0.5)
        ax, ay = at(0.0, -b_len + d)
        bx, by = at(-a_len + d, 0.0)
        return (
            Box(_r3((ax, ay, hz)), _r3((a_len, d, hz)), round(yaw, 4), tex, name=f"lshape_{n}_a"),
            Box(_r3((bx, by, hz)), _r3((d, b_len, hz)), round(yaw, 4), tex, name=f"lshape_{n}_b"),
        )
    if kind == "table":  # top + 4 legs; underside ≥ 0.3 m so the velocity robot passes under
        hx, hy = rng.uniform(0.35, 0.8), rng.uniform(0.3, 0.5)
        top_z = rng.choice([rng.uniform(0.35, 0.45), rng.uniform(0.7, 0.76)])
        th = 0.02
        leg_r = rng.uniform(0.02, 0.035)
        solids: list[Solid] = [Box(_r3((x, y, top_z - th)), _r3((hx, hy, th)), round(yaw, 4), tex, name=f"table_{n}_top")]
        inset = 0.06
        leg_h = (top_z - 2 * th) / 2
        for k, (sx, sy) in enumerate([(-1, -1), (1, -1), (1, 1), (-1, 1)]):
            lx, ly = at(sx * (hx - inset), sy * (hy - inset))
            solids.append(Cylinder(_r3((lx, ly, leg_h)), round(float(leg_r), 4), round(float(leg_h), 4), tex, name=f"table_{n}_leg{k}"))
        return tuple(solids)
    if kind == "chair":  # movable: the velocity robot can push it
        mass = round(float(rng.uniform(1.0, 3.0)), 2)
        if rng.random() < 0.5:
            h = rng.uniform(0.18, 0.25)
            hz = rng.uniform(0.2, 0.45)
            return (Box(_r3((x, y, hz)), _r3((h, h, hz)), round(yaw, 4), tex, movable=True, mass=mass, name=f"chair_{n}"),)
        r, hz = rng.uniform(0.14, 0.22), rng.uniform(0.2, 0.35)
        return (Cylinder(_r3((x, y, hz)), round(float(r), 4), round(float(hz), 4), tex, movable=True, mass=mass, name=f"stool_{n}"),)
    raise ValueError(f"furniture kind: unknown {kind!r}")


_FURNITURE_KINDS = ("box", "cylinder", "lshape", "table", "chair")
_FURNITURE_WEIGHTS = np.array([0.28, 0.14, 0.1, 0.24, 0.24])


def _door_keepouts(layout: _Layout, s: SceneSettings) -> list[_Rect]:
    out = []
    for w in layout.walls:
        for lo, hi in w.doors:
            d = s.door_keepout + s.wall_thickness / 2
            if w.axis == "x":
                out.append(_Rect(lo - 0.1, w.coord - d, hi + 0.1, w.coord + d))
            else:
                out.append(_Rect(w.coord - d, lo - 0.1, w.coord + d, hi + 0.1))
    return out


def _overlaps(a: _Rect, b: _Rect, gap: float = 0.0) -> bool:
    return a.x0 < b.x1 + gap and b.x0 < a.x1 + gap and a.y0 < b.y1 + gap and b.y0 < a.y1 + gap


def _fits(aabb: _Rect, inner: _Rect, placed: list[_Piece], keepouts: list[_Rect], s: SceneSettings) -> bool:
    """Inside the room, flush with a wall or ≥ clearance from it, clear of doors and pieces."""
    if aabb.x0 < inner.x0 - _EPS or aabb.y0 < inner.y0 - _EPS or aabb.x1 > inner.x1 + _EPS or aabb.y1 > inner.y1 + _EPS:
        return False
    for gap in (aabb.x0 - inner.x0, aabb.y0 - inner.y0, inner.x1 - aabb.x1, inner.y1 - aabb.y1):
        if 0.02 < gap < s.clearance:
            return False
    if any(_overlaps(aabb, k) for k in keepouts):
        return False
    return not any(_overlaps(aabb, p.aabb, s.clearance) for p in placed)


def _inner(room: _Rect, s: SceneSettings) -> _Rect:
    """The room's floor inside its walls' faces."""
    t2 = s.wall_thickness / 2
    return _Rect(room.x0 + t2, room.y0 + t2, room.x1 - t2, room.y1 - t2)


def _furnish_room(rng: np.random.Generator, room: _Rect, keepouts: list[_Rect], placed: list[_Piece],
                  s: SceneSettings, counter: list[int]) -> list[_Piece]:
    inner = _inner(room, s)
    n = min(int(rng.poisson(s.furniture_density * room.w * room.h)), s.max_furniture_per_room)
    out: list[_Piece] = []
    for _ in range(n):
        kind = _FURNITURE_KINDS[int(rng.choice(len(_FURNITURE_KINDS), p=_FURNITURE_WEIGHTS))]
        for _attempt in range(12):
            against_wall = kind in ("box", "lshape") and rng.random() < 0.6
            yaw = float(rng.choice([0.0, np.pi / 2, np.pi, -np.pi / 2]))
            if not against_wall and kind in ("box", "table", "chair") and rng.random() < 0.35:
                yaw = float(rng.uniform(-np.pi, np.pi))
            x, y = float(rng.uniform(inner.x0, inner.x1)), float(rng.uniform(inner.y0, inner.y1))
            solids = _make_piece(rng, kind, x, y, yaw, counter[0])
            aabb = _aabb_of(solids)
            if against_wall:  # slide flush against the nearest wall
                gaps = [aabb.x0 - inner.x0, inner.x1 - aabb.x1, aabb.y0 - inner.y0, inner.y1 - aabb.y1]
                shift = _flush(aabb, inner, int(np.argmin(gaps)))
                solids = tuple(_shifted(sol, *shift) for sol in solids)
                aabb = _aabb_of(solids)
            if _fits(aabb, inner, placed + out, keepouts, s):
                out.append(_Piece(solids, aabb))
                counter[0] += 1
                break
    return out


def _shifted(sol: Solid, dx: float, dy: float) -> Solid:
    cx, cy, cz = sol.center
    return replace(sol, center=_r3((cx + dx, cy + dy, cz)))


_HOUSE_FURNITURE = ("box", "table", "lshape", "cylinder")  # sofas, beds, cabinets; desks; counters; pots
_HOUSE_WEIGHTS = np.array([0.5, 0.25, 0.15, 0.1])
_LSHAPE_CORNER = {0: (0, 2), 1: (1, 2), 2: (1, 3), 3: (0, 3)}  # yaw / (π/2) → the room corner its bend sits in


def _flush(aabb: _Rect, inner: _Rect, side: int) -> tuple[float, float]:
    """The shift that puts `aabb` flush with side 0 (west), 1 (east), 2 (south) or 3 (north) of `inner`."""
    return [(inner.x0 - aabb.x0, 0.0), (inner.x1 - aabb.x1, 0.0), (0.0, inner.y0 - aabb.y0), (0.0, inner.y1 - aabb.y1)][side]


def _backed(walls: list[_WallLine], room: _Rect, side: int, aabb: _Rect) -> bool:
    """Whether a solid wall stands behind `aabb` along `side` of `room` (not an opening, not an open cut)."""
    axis, coord = [("y", room.x0), ("y", room.x1), ("x", room.y0), ("x", room.y1)][side]
    a, b = (aabb.y0, aabb.y1) if axis == "y" else (aabb.x0, aabb.x1)
    for w in walls:
        if w.axis == axis and abs(w.coord - coord) < _EPS and w.lo - _EPS <= a and b <= w.hi + _EPS:
            return not any(lo < b and a < hi for lo, hi in w.doors)
    return False


def _furnish_house_room(rng: np.random.Generator, room: _Rect, walls: list[_WallLine], keepouts: list[_Rect],
                        placed: list[_Piece], s: SceneSettings, counter: list[int]) -> list[_Piece]:
    """Fixed furniture along the walls, off the walking lines: sofas, beds, cabinets and desks flush
    with one wall, their long side along it; counters and pots in a corner; never against an open cut."""
    inner = _inner(room, s)
    n = min(int(rng.poisson(s.house_furniture_density * room.w * room.h)), s.max_furniture_per_room)
    out: list[_Piece] = []
    for _ in range(n):
        kind = _HOUSE_FURNITURE[int(rng.choice(len(_HOUSE_FURNITURE), p=_HOUSE_WEIGHTS))]
        for _attempt in range(12):
            quarter = int(rng.integers(0, 4))
            x, y = float(rng.uniform(inner.x0, inner.x1)), float(rng.uniform(inner.y0, inner.y1))
            if kind == "lshape":
                sides = _LSHAPE_CORNER[quarter]
            elif kind == "cylinder":
                sides = (int(rng.integers(0, 2)), int(rng.integers(2, 4)))
            else:  # quarter 0, 2: long side along x, against the south or north wall; 1, 3: along y
                pair = (2, 3) if quarter % 2 == 0 else (0, 1)
                sides = (pair[int(rng.integers(0, 2))],)
            solids = _make_piece(rng, kind, x, y, float(quarter * np.pi / 2 if quarter < 3 else -np.pi / 2), counter[0])
            for side in sides:
                solids = tuple(_shifted(sol, *_flush(_aabb_of(solids), inner, side)) for sol in solids)
            aabb = _aabb_of(solids)
            if all(_backed(walls, room, side, aabb) for side in sides) and _fits(aabb, inner, placed + out, keepouts, s):
                out.append(_Piece(solids, aabb))
                counter[0] += 1
                break
    return out


def _make_movable(rng: np.random.Generator, kind: str, x: float, y: float, yaw: float, n: int,
                  s: SceneSettings) -> Solid:
    """A light object the velocity robot can push: a chair (a seat-sized block, `chair_mass`) or a
    cardboard box (`carton_mass`)."""
    tex = sample_texture(rng, "furniture")
    if kind == "chair":
        h, hz = rng.uniform(0.2, 0.25), rng.uniform(0.22, 0.45)
        mass = round(float(rng.uniform(*s.chair_mass)), 2)
        return Box(_r3((x, y, hz)), _r3((h, h, hz)), round(yaw, 4), tex, movable=True, mass=mass, name=f"chair_{n}")
    hx, hy, hz = rng.uniform(0.15, 0.3), rng.uniform(0.15, 0.3), rng.uniform(0.12, 0.3)
    mass = round(float(rng.uniform(*s.carton_mass)), 2)
    return Box(_r3((x, y, hz)), _r3((hx, hy, hz)), round(yaw, 4), tex, movable=True, mass=mass, name=f"carton_{n}")


def _place_movables(rng: np.random.Generator, room: _Rect, keepouts: list[_Rect], placed: list[_Piece],
                    s: SceneSettings, counter: list[int]) -> list[_Piece]:
    """Chairs and cardboard boxes anywhere on the room's floor (0.3 m apart, out of the openings)."""
    inner = _inner(room, s)
    near = replace(s, clearance=0.3)
    n = min(int(rng.poisson(s.house_movable_density * room.w * room.h)), s.house_max_movables_per_room)
    out: list[_Piece] = []
    for _ in range(n):
        kind = "chair" if rng.random() < 0.6 else "carton"
        for _attempt in range(12):
            x, y = float(rng.uniform(inner.x0, inner.x1)), float(rng.uniform(inner.y0, inner.y1))
            solids = (_make_movable(rng, kind, x, y, float(rng.uniform(-np.pi, np.pi)), counter[0], s),)
            aabb = _aabb_of(solids)
            if _fits(aabb, inner, placed + out, keepouts, near):
                out.append(_Piece(solids, aabb))
                counter[0] += 1
                break
    return out


# ---------------------------------------------------------------- navigability check


def _rasterise(solids: tuple[Solid, ...], b: _Rect, res: float, radius: float, height: float) -> np.ndarray:
    """Cells (row = y, col = x) whose centre the robot's centre cannot occupy: footprints of
    solids reaching into [0.02, height] m, grown by `radius` (boxes: half extents + radius,
    slightly conservative at corners)."""
    nx, ny = int(np.ceil(b.w / res)), int(np.ceil(b.h / res))
    xs = b.x0 + (np.arange(nx) + 0.5) * res
    ys = b.y0 + (np.arange(ny) + 0.5) * res
    occ = np.zeros((ny, nx), dtype=bool)
    for sol in solids:
        z0, z1 = sol.z_range
        if z1 < 0.02 or z0 > height:
            continue
        if isinstance(sol, Box):
            reach = np.hypot(sol.half_extents[0], sol.half_extents[1]) + radius
        else:
            reach = sol.radius + radius
        cx, cy = sol.center[0], sol.center[1]
        j0, j1 = np.searchsorted(xs, cx - reach), np.searchsorted(xs, cx + reach)
        i0, i1 = np.searchsorted(ys, cy - reach), np.searchsorted(ys, cy + reach)
        if j1 <= j0 or i1 <= i0:
            continue
        gx, gy = np.meshgrid(xs[j0:j1] - cx, ys[i0:i1] - cy)
        if isinstance(sol, Box):
            c, s_ = np.cos(sol.yaw), np.sin(sol.yaw)
            lx, ly = c * gx + s_ * gy, -s_ * gx + c * gy
            hit = (np.abs(lx) <= sol.half_extents[0] + radius) & (np.abs(ly) <= sol.half_extents[1] + radius)
        else:
            hit = gx**2 + gy**2 <= (sol.radius + radius) ** 2
        occ[i0:i1, j0:j1] |= hit
    return occ


def _navigable(solids: tuple[Solid, ...], b: _Rect, s: SceneSettings) -> bool:
    """One connected free region (pockets < min_pocket_area ignored) for every robot size."""
    for radius, height in s.robots:
        free = ~_rasterise(solids, b, s.check_resolution, radius, height)
        n, labels, stats, _ = cv2.connectedComponentsWithStats(free.astype(np.uint8), connectivity=4)
        areas = stats[1:, cv2.CC_STAT_AREA] * s.check_resolution**2
        if int(np.sum(areas >= s.min_pocket_area)) != 1:
            return False
    return True


# ---------------------------------------------------------------- public API


def generate_scene(seed: int, kind: SceneKind = "mixed", settings: SceneSettings = SceneSettings(),
                   scene_id: str | None = None) -> Scene:
    """A procedural indoor scene, the same for the same (seed, kind, settings).

    kind: "rooms" (2-5 rooms by binary partition), "corridor" (rooms either side of a
    corridor), "open" (two large rooms joined by a 2-3 m opening), "mixed" (one of these,
    chosen by the seed), "house" (an open-plan home, 10-16 m a side: 3-5 large rooms joined by
    1.5-3 m openings, furniture along the walls, chairs and boxes to push; `_generate_house`).
    """
    if kind not in ("rooms", "corridor", "open", "mixed", "house"):
        raise ValueError(f"kind: expected 'rooms', 'corridor', 'open', 'mixed' or 'house', got {kind!r}")
    rng = np.random.default_rng(seed)
    if kind == "house":
        return _generate_house(rng, seed, settings, scene_id)
    if kind == "mixed":  # the kinds before "house" only, so that mixed scenes never change
        kind = ("rooms", "corridor", "open")[int(rng.integers(0, 3))]
    w = round(float(rng.uniform(*settings.side)), 1)
    h = round(float(rng.uniform(*settings.side)), 1)
    b = _Rect(round(-w / 2, 2), round(-h / 2, 2), round(w / 2, 2), round(h / 2, 2))
    if kind == "corridor":
        layout = _layout_corridor(rng, b, settings)
    else:
        layout = _layout_rooms(rng, b, settings, wide=(kind == "open"))
    room_tex = [sample_texture(rng, "wall") for _ in layout.rooms]
    walls = _walls_to_boxes(layout, room_tex, settings)
    keepouts = _door_keepouts(layout, settings)
    pieces: list[_Piece] = []
    counter = [0]
    density = settings.furniture_density * (1.6 if kind == "open" else 1.0)
    furn_settings = replace(settings, furniture_density=density)
    for room in layout.rooms:
        pieces += _furnish_room(rng, room, keepouts, pieces, furn_settings, counter)
    return _finished_scene(rng, seed, kind, settings, scene_id, layout, walls, pieces)


def _finished_scene(rng: np.random.Generator, seed: int, kind: str, settings: SceneSettings, scene_id: str | None,
                    layout: _Layout, walls: list[Box], pieces: list[_Piece], **metadata: Any) -> Scene:
    """Drop furniture, last placed first, until both robots can reach all free space; the Scene."""
    b = layout.bounds
    while pieces and not _navigable(tuple(walls) + tuple(x for p in pieces for x in p.solids), b, settings):
        pieces.pop()
    return Scene(
        scene_id=scene_id if scene_id is not None else f"gen_{kind}_{seed}",
        seed=int(seed),
        bounds=(b.x0, b.y0, b.x1, b.y1),
        floor_texture=sample_texture(rng, "floor"),
        wall_height=settings.wall_height,
        walls=tuple(walls),
        obstacles=tuple(x for p in pieces for x in p.solids),
        metadata={"kind": kind, "rooms": [[r.x0, r.y0, r.x1, r.y1] for r in layout.rooms], **metadata},
    )


def _generate_house(rng: np.random.Generator, seed: int, s: SceneSettings, scene_id: str | None) -> Scene:
    """The "house" kind: an open-plan home of `house_side` with 3-5 large rooms joined by wide
    openings, fixed furniture along the walls and light chairs and boxes to push. metadata
    "openings": every opening as [x0, y0, x1, y1] (its centre line)."""
    w = round(float(rng.uniform(*s.house_side)), 1)
    h = round(float(rng.uniform(*s.house_side)), 1)
    b = _Rect(round(-w / 2, 2), round(-h / 2, 2), round(w / 2, 2), round(h / 2, 2))
    layout = _layout_house(rng, b, s)
    room_tex = [sample_texture(rng, "wall") for _ in layout.rooms]
    walls = _walls_to_boxes(layout, room_tex, s)
    keepouts = _door_keepouts(layout, s)
    pieces: list[_Piece] = []
    counter = [0]
    for room in layout.rooms:
        pieces += _furnish_house_room(rng, room, layout.walls, keepouts, pieces, s, counter)
    for room in layout.rooms:
        pieces += _place_movables(rng, room, keepouts, pieces, s, counter)
    openings = [[lo, w.coord, hi, w.coord] if w.axis == "x" else [w.coord, lo, w.coord, hi]
                for w in layout.walls for lo, hi in w.doors]
    return _finished_scene(rng, seed, "house", s, scene_id, layout, walls, pieces, openings=openings)


_VALIDATION_SEEDS = (
    1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010, 1011, 1012, 1013, 1014, 1015,
)
_HOUSE_SEEDS = (
    2001, 2002, 2003, 2004, 2005, 2006, 2007, 2008, 2009, 2010, 2011, 2012, 2013, 2014, 2015,
)
_VALIDATION_KINDS: tuple[SceneKind, ...] = ("rooms", "corridor", "open")


def validation_scene_seeds() -> dict[str, tuple[int, SceneKind]]:
    """The named validation split: scene_id ("val_00".."val_14") → (seed, kind).

    15 scenes, like iGibson's 15 default scenes (Habitat's Gibson validation split has 14).
    The kinds cycle rooms / corridor / open. Stable: never reorder, only append.
    """
    return {
        f"val_{i:02d}": (seed, _VALIDATION_KINDS[i % len(_VALIDATION_KINDS)])
        for i, seed in enumerate(_VALIDATION_SEEDS)
    }


def validation_scene(scene_id: str) -> Scene:
    """One scene of the validation split by its id, e.g. "val_03"."""
    split = validation_scene_seeds()
    if scene_id not in split:
        raise ValueError(f"scene_id: expected one of {list(split)}, got {scene_id!r}")
    seed, kind = split[scene_id]
    return generate_scene(seed, kind, scene_id=scene_id)


def house_scene_seeds() -> dict[str, tuple[int, SceneKind]]:
    """The house split: scene_id ("house_00".."house_14") → (seed, "house"): 15 open-plan homes,
    like the 15 iGibson homes of the paper's velocity table. Stable: never reorder, only append."""
    return {f"house_{i:02d}": (seed, "house") for i, seed in enumerate(_HOUSE_SEEDS)}


def house_scene(scene_id: str) -> Scene:
    """One scene of the house split by its id, e.g. "house_03"."""
    split = house_scene_seeds()
    if scene_id not in split:
        raise ValueError(f"scene_id: expected one of {list(split)}, got {scene_id!r}")
    seed, kind = split[scene_id]
    return generate_scene(seed, kind, scene_id=scene_id)


# ---------------------------------------------------------------- designed scenes

_WALL_T = 0.1
_DESIGNED_TEXTURES = (
    Texture("bricks", ((178, 96, 74), (225, 220, 210)), scale=0.8, seed=11),
    Texture("stripes", ((90, 130, 180), (225, 230, 240), (40, 50, 70)), scale=0.6, seed=12),
    Texture("noise", ((110, 160, 90), (220, 235, 200)), scale=1.0, seed=13),
    Texture("dots", ((230, 215, 170), (120, 60, 40), (40, 90, 120)), scale=0.7, seed=14),
)
_DESIGNED_FLOOR = Texture("wood", ((170, 120, 70), (110, 70, 35)), scale=1.0, seed=15)
_OBSTACLE_TEXTURE = Texture("checker", ((30, 30, 30), (235, 200, 40)), scale=0.5, seed=16)


def _room_walls(x0: float, y0: float, x1: float, y1: float, height: float) -> tuple[Box, ...]:
    """Four walls centred on the rectangle's edges, each with its own texture."""
    t = _WALL_T
    cx, cy, hw, hh = (x0 + x1) / 2, (y0 + y1) / 2, (x1 - x0) / 2, (y1 - y0) / 2
    z = height / 2
    return (
        Box((cx, y0, z), (hw + t / 2, t / 2, z), texture=_DESIGNED_TEXTURES[0], name="wall_south"),
        Box((x1, cy, z), (t / 2, hh + t / 2, z), texture=_DESIGNED_TEXTURES[1], name="wall_east"),
        Box((cx, y1, z), (hw + t / 2, t / 2, z), texture=_DESIGNED_TEXTURES[2], name="wall_north"),
        Box((x0, cy, z), (t / 2, hh + t / 2, z), texture=_DESIGNED_TEXTURES[3], name="wall_west"),
    )


def _designed_empty_room() -> Scene:
    return Scene("empty_room", 0, (-3.0, -3.0, 3.0, 3.0), _DESIGNED_FLOOR,
                 walls=_room_walls(-3.0, -3.0, 3.0, 3.0, 2.5),
                 metadata={"start": [-2.0, 0.0, 0.0], "goal": [2.0, 0.0]})


def _designed_one_wall() -> Scene:
    """An 8 m × 8 m room with a 3 m wall segment across its middle (x = 0, y ∈ [−1.5, 1.5])."""
    seg = Box((0.0, 0.0, 1.25), (_WALL_T / 2, 1.5, 1.25), texture=_OBSTACLE_TEXTURE, name="segment")
    return Scene("one_wall", 0, (-4.0, -4.0, 4.0, 4.0), _DESIGNED_FLOOR,
                 walls=_room_walls(-4.0, -4.0, 4.0, 4.0, 2.5) + (seg,),
                 metadata={"start": [-2.5, 0.0, 0.0], "goal": [2.5, 0.0]})


def _designed_obstacle_between() -> Scene:
    """An 8 m × 6 m room; a 2 m wide, 1 m tall box at the origin between start (−2.5, 0)
    and goal (2.5, 0), so the straight line is blocked and a detour is ~0.5 m longer."""
    block = Box((0.0, 0.0, 0.5), (0.2, 1.0, 0.5), texture=_OBSTACLE_TEXTURE, name="obstacle")
    return Scene("obstacle_between", 0, (-4.0, -3.0, 4.0, 3.0), _DESIGNED_FLOOR,
                 walls=_room_walls(-4.0, -3.0, 4.0, 3.0, 2.5), obstacles=(block,),
                 metadata={"start": [-2.5, 0.0, 0.0], "goal": [2.5, 0.0]})


_DESIGNED = {
    "empty_room": _designed_empty_room,
    "one_wall": _designed_one_wall,
    "obstacle_between": _designed_obstacle_between,
}


def designed_scene(name: DesignedName) -> Scene:
    """A hand-made scene for tests and demos; metadata holds a suggested "start" [x, y, yaw]
    and "goal" [x, y]. Names: "empty_room", "one_wall", "obstacle_between"."""
    if name not in _DESIGNED:
        raise ValueError(f"designed scene name: expected one of {list(_DESIGNED)}, got {name!r}")
    return _DESIGNED[name]()


# ---------------------------------------------------------------- JSON
#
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
    """Write `scene_to_json(scene)` to `path` (indented, UTF-8)."""
    Path(path).write_text(json.dumps(scene_to_json(scene), indent=1), encoding="utf-8")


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
    base: Path | None = None
    if isinstance(source, (str, Path)):
        path = Path(source)
        try:
            d = json.loads(path.read_text(encoding="utf-8"))
        except json.JSONDecodeError as e:
            raise ValueError(f"{path}: not valid JSON ({e})") from e
        base = path.parent
    else:
        d = source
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
