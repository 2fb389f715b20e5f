"""The "house" scene kind and its split (house_00..house_14): open plan, wide openings, furniture along
the walls, light movable objects the velocity robot pushes, and put back at every trial (V12)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pybullet as p
import pytest

from protocol.messages import Command
from simhost.world.motors import sim_motor
from simhost.world import scene_furnishing, scene_generator, scene_layout
from simhost.world.geodesic import segments_free
from simhost.world.scene_ids import load_scene
from simhost.world.designed_scenes import designed_scene
from simhost.world.scene_generator import generate_scene
from simhost.world.scene_sets import house_scene, house_scene_seeds
from simhost.world.scene_settings import SceneSettings
from simhost.world.camera import CameraSettings
from simhost.world.sim_body import SimBody, SimBodySettings

SETTINGS = SceneSettings()
HOUSES = [house_scene(sid) for sid in house_scene_seeds()]


def test_house_split_ids_and_generated_ids() -> None:
    assert list(house_scene_seeds()) == [f"house_{i:02d}" for i in range(15)]
    assert all(s.metadata["kind"] == "house" for s in HOUSES)
    assert load_scene("house_03") == HOUSES[3]
    assert load_scene("gen_house_3") == generate_scene(3, "house")
    assert load_scene("gen_house_3").scene_id == "gen_house_3"
    assert generate_scene(3, "house") != generate_scene(4, "house")
    with pytest.raises(ValueError, match="house_00"):
        load_scene("house_99")


@pytest.mark.parametrize("scene", HOUSES, ids=lambda s: s.scene_id)
def test_house_is_navigable_open_plan_with_wide_openings(scene) -> None:
    x0, y0, x1, y1 = scene.bounds
    lo, hi = SETTINGS.house_side
    assert lo <= x1 - x0 <= hi and lo <= y1 - y0 <= hi
    assert scene_generator._navigable(scene.solids, scene_layout.Rect(*scene.bounds), SETTINGS)
    rooms = scene.metadata["rooms"]
    assert SETTINGS.house_rooms[0] <= len(rooms) <= SETTINGS.house_rooms[1]
    assert all(min(r[2] - r[0], r[3] - r[1]) >= SETTINGS.house_min_room_side - 1e-6 for r in rooms)
    for ox0, oy0, ox1, oy1 in scene.metadata["openings"]:
        # widths to the cm: openings start on a 1 cm grid
        assert SETTINGS.house_opening_width[0] - 0.01 <= math.hypot(ox1 - ox0, oy1 - oy0) <= SETTINGS.house_opening_width[1] + 0.01
    lintels = [w for w in scene.walls if w.name.startswith("lintel")]
    assert len(lintels) == len(scene.metadata["openings"])
    assert all(2 * max(w.half_extents[:2]) >= SETTINGS.house_opening_width[0] - 0.01 for w in lintels)


def test_houses_have_light_movable_chairs_and_boxes() -> None:
    movable = [o for s in HOUSES for o in s.obstacles if o.movable]
    chairs = [o for o in movable if o.name.startswith("chair")]
    cartons = [o for o in movable if o.name.startswith("carton")]
    assert chairs and cartons and len(chairs) + len(cartons) == len(movable)
    assert all(SETTINGS.chair_mass[0] <= o.mass <= SETTINGS.chair_mass[1] for o in chairs)
    assert all(SETTINGS.carton_mass[0] <= o.mass <= SETTINGS.carton_mass[1] for o in cartons)
    assert sum(1 for s in HOUSES if any(o.movable for o in s.obstacles)) >= 12  # nearly every house


def _gap_to_room_walls(aabb: scene_layout.Rect, room: list[float], t: float) -> float:
    """The smallest gap [m] between a footprint box and the inner faces of its room's walls."""
    rx0, ry0, rx1, ry1 = room[0] + t / 2, room[1] + t / 2, room[2] - t / 2, room[3] - t / 2
    return min(aabb.x0 - rx0, aabb.y0 - ry0, rx1 - aabb.x1, ry1 - aabb.y1)


def test_fixed_furniture_stands_along_the_walls() -> None:
    """Off the walking lines: every fixed piece (a table: its top and legs) touches its room's walls."""
    t = SETTINGS.wall_thickness
    n = 0
    for scene in HOUSES:
        pieces: dict[str, list] = {}
        for o in scene.obstacles:
            if not o.movable:  # "table_3_top", "table_3_leg0" → "table_3"
                pieces.setdefault("_".join(o.name.split("_")[:2]), []).append(o)
        for name, solids in pieces.items():
            aabb = scene_furnishing._aabb_of(tuple(solids))
            cx, cy = (aabb.x0 + aabb.x1) / 2, (aabb.y0 + aabb.y1) / 2
            room = next(r for r in scene.metadata["rooms"] if r[0] <= cx <= r[2] and r[1] <= cy <= r[3])
            assert _gap_to_room_walls(aabb, room, t) <= 1e-3, (scene.scene_id, name)
            near = scene_layout.Rect(aabb.x0 - 0.02, aabb.y0 - 0.02, aabb.x1 + 0.02, aabb.y1 + 0.02)
            assert any(scene_furnishing._overlaps(near, scene_furnishing._aabb_of((w,))) for w in scene.walls
                       if not w.name.startswith("lintel")), (scene.scene_id, name)  # a wall, not an open cut
            n += 1
    assert n >= 15 * 3


def test_the_velocity_robot_pushes_the_heaviest_chair() -> None:
    chair = dataclasses.replace(scene_furnishing._make_movable(np.random.default_rng(0), "chair", 0.0, 0.0, 0.0, 0, SETTINGS),
                                mass=SETTINGS.chair_mass[1], name="chair")
    scene = dataclasses.replace(designed_scene("empty_room"), obstacles=(chair,))
    with SimBody(scene, SimBodySettings(motor="velocity", camera=CameraSettings(enabled=False))) as body:
        body.reset(-1.0, 0.0, 0.0)
        for k in range(120):
            body.step(Command(seq=k, mode="velocity", linear=1.0))
        x, y, _, _ = body.world.body_pose("chair")
        assert x > 0.5  # pushed along, not a wall


def _a_push(scene) -> tuple[str, tuple[float, float, float]]:
    """A movable object and a start 0.6 m from it, facing it, with 1.5 m of open floor beyond it."""
    solids = [o for o in scene.obstacles if o.movable]
    for target in solids:
        rest = dataclasses.replace(scene, obstacles=tuple(o for o in scene.obstacles if o is not target))
        grid = sim_motor("velocity").grid(rest)
        cx, cy = target.center[:2]
        for k in range(8):
            yaw = k * math.pi / 4
            dx, dy = math.cos(yaw), math.sin(yaw)
            start = (cx - 0.6 * dx, cy - 0.6 * dy)
            if segments_free(grid, np.array([start]), np.array([(cx + 1.5 * dx, cy + 1.5 * dy)]))[0]:
                return target.name, (*start, yaw)
    raise AssertionError(f"{scene.scene_id}: no movable object with open floor around it")


def test_movable_objects_are_back_in_place_every_trial() -> None:
    """V12: what the robot pushed away in trial 1 stands where it was when trial 2 starts."""
    scene = HOUSES[0]
    names = [o.name for o in scene.obstacles if o.movable]
    target, start = _a_push(scene)
    with SimBody(scene, SimBodySettings(motor="velocity", camera=CameraSettings(enabled=False))) as body:
        world = body.world
        placed = {n: world.body_pose(n) for n in names}
        body.reset(*start)  # trial 1: drive straight into it
        for k in range(60):
            body.step(Command(seq=k, mode="velocity", linear=1.0))
        assert math.dist(world.body_pose(target)[:2], placed[target][:2]) > 0.3
        body.reset(*start)  # trial 2
        for n in names:
            assert np.allclose(world.body_pose(n), placed[n], atol=1e-6), n
        _, orn = p.getBasePositionAndOrientation(world.body_id(target), physicsClientId=world.client)
        assert np.allclose(p.getEulerFromQuaternion(orn)[:2], 0.0, atol=1e-6)  # upright


def test_house_kind_leaves_the_other_kinds_alone() -> None:
    """`mixed` draws among the kinds before `house`, so no existing generated scene changed."""
    assert all(generate_scene(seed).metadata["kind"] in ("rooms", "corridor", "open") for seed in range(12))
