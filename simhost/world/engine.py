"""The pybullet layer: builds a `Scene` in a DIRECT (headless) physics client, renders camera
frames, casts rays, steps physics. The visual meshes it builds are `mesh_builders.py`'s; the
occupancy of a mesh scene by its rays is `raycast_occupancy.py`'s.

Only this module and the robot bodies it builds (`robot_bodies.py`) call pybullet (STYLE.md,
dm_control layering). Everything else, the robots too, talks to a `World` through named accessors.

Rendering: by `WorldSettings.renderer` (`camera.py`): pybullet's ER_TINY_RENDERER (CPU,
deterministic: "tiny") or the GL camera (moderngl on EGL, `gl_camera.py`: "gl"), the same view
and projection matrices for both; square 90°×90° field of view by default. Textures are drawn
by `textures.py`, written as PNG to a per-world directory and mapped by texture coordinates in
metres / `Texture.scale`, so a pattern keeps its physical
size on any surface (a 10 m wall is not one stretched tile). Robot bodies carry no visual
shape, so a camera placed inside its robot sees the room, not the robot.
"""

from __future__ import annotations

import hashlib
import logging
import math
import shutil
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import cv2
import numpy as np
import pybullet as p

from simhost.world.camera import DEFAULT_RENDERER, VisualPart, resolve_renderer
from simhost.world.mesh_builders import box_mesh, cylinder_mesh, grid_quad, visual_part
from simhost.world.mesh_files import MESH_SUFFIXES, MeshData, load_mesh, save_obj
from simhost.world.render_cache import RenderCache
from simhost.world.robot_bodies import FreightBody, cylinder_body, freight_body, puck_body
from simhost.world.scene_model import Box, Scene, Solid, Texture
from simhost.world.textures import DEFAULT_SIZE, texture_image
from protocol.messages import CONTROL_HZ

log = logging.getLogger("simhost.world.engine")

_MAX_RAYS = 16383  # results one rayTestBatch call returns at most (16384 rays give 16383 results)
_EYE_NUDGE = 1.2345e-5  # [m] see World.render


@dataclass(frozen=True)
class WorldSettings:
    """Physics and rendering settings of a World."""

    physics_hz: float = 120.0  # [Hz] physics step rate (iGibson default)
    control_hz: float = CONTROL_HZ  # [Hz] control / render rate; physics_hz / control_hz must be whole
    gravity: float = 9.81  # [m/s²]
    texture_px: int = DEFAULT_SIZE  # [px] side of one texture tile
    ceiling: bool = True  # a visual-only ceiling at wall_height (no sky above the walls)
    ceiling_texture: Texture = Texture("noise", ((236, 234, 228), (196, 194, 188)), scale=1.5, seed=7)
    floor: bool | None = None  # add a floor plane; None: only when the scene has no mesh
    floor_friction: float = 0.6  # [-] lateral friction of the floor (chairs slide on it)
    object_friction: float = 0.5  # [-] lateral friction of scene solids
    near: float = 0.01  # [m] camera near plane
    far: float = 40.0  # [m] camera far plane
    light_direction: tuple[float, float, float] = (0.35, 0.25, 1.0)  # towards the light
    ambient: float = 0.65  # [-] light coefficients of the tiny renderer
    diffuse: float = 0.4  # [-]
    specular: float = 0.0  # [-] off: highlights move with the camera and flicker
    cylinder_segments: int = 16  # facets of a cylinder's visual mesh (legs use half)
    texture_dir: str | None = None  # PNG cache directory; None: a temporary one, removed on close
    renderer: str = DEFAULT_RENDERER  # "auto" | "gl" | "tiny" (camera.py)


class Contact(NamedTuple):
    """One contact point between two bodies, as pybullet reports it (`getContactPoints`)."""

    flag: int
    body_a: int
    body_b: int
    link_a: int  # −1: the base
    link_b: int
    position_on_a: tuple[float, float, float]  # [m]
    position_on_b: tuple[float, float, float]  # [m]
    normal_on_b: tuple[float, float, float]  # unit, on B, pointing towards A
    distance: float  # [m] negative: penetration
    normal_force: float  # [N]
    friction_1: float  # [N]
    friction_direction_1: tuple[float, float, float]
    friction_2: float  # [N]
    friction_direction_2: tuple[float, float, float]


def check_rates(physics_hz: float, control_hz: float) -> int:
    """Physics steps per control step; ValueError unless physics_hz / control_hz is whole."""
    if not (physics_hz > 0 and control_hz > 0):
        raise ValueError(f"rates: expected physics_hz > 0 and control_hz > 0, got {physics_hz}, {control_hz}")
    ratio = physics_hz / control_hz
    n = round(ratio)
    if n < 1 or abs(ratio - n) > 1e-9:
        raise ValueError(
            f"rates: physics_hz / control_hz must be a whole number >= 1, got {physics_hz} / {control_hz} = {ratio:g}"
        )
    return n


class World:
    """One pybullet DIRECT client holding one scene.

    Bodies are named after their solids (`Solid.name`, else "wall_3", "obstacle_7"); the floor
    is "floor", a mesh environment "mesh". Use as a context manager or call `close()`.
    `render_cache`: camera frames kept while the world has not moved (`render_cache.py`).
    """

    def __init__(self, scene: Scene, settings: WorldSettings = WorldSettings(),
                 render_cache: RenderCache | None = None) -> None:
        self.scene = scene
        self.settings = settings
        self._render_cache = render_cache
        if render_cache is not None:
            render_cache.bind(hashlib.sha1(f"{scene!r}|{settings!r}".encode()).hexdigest())
        self._as_built = True  # no physics step since the world was built (or a state saved then restored)
        self._states_as_built: set[int] = set()
        self.substeps = check_rates(settings.physics_hz, settings.control_hz)
        self.physics_dt = 1.0 / settings.physics_hz  # [s]
        self.control_dt = 1.0 / settings.control_hz  # [s]
        self._steps = 0
        self._own_dir = settings.texture_dir is None
        self._tex_dir = Path(tempfile.mkdtemp(prefix="mbcx_tex_") if self._own_dir else settings.texture_dir)  # type: ignore[arg-type]
        self._tex_dir.mkdir(parents=True, exist_ok=True)
        self._textures: dict[Texture, int] = {}
        self._bodies: dict[str, int] = {}
        self._movable: set[int] = set()
        self._robots: set[int] = set()
        self.renderer = resolve_renderer(settings.renderer)  # "gl" | "tiny"
        self._visuals: list[VisualPart] = []  # what the GL camera draws, filled as bodies are built
        self._gl_camera = None  # built at the first GL frame (camera.py: contexts are per process)
        self._mesh_data: MeshData | None = None  # the environment mesh as the GL camera draws it
        if self.renderer == "gl" and scene.mesh_path is not None and scene.mesh_path.lower().endswith(".urdf"):
            if settings.renderer == "gl":
                raise ValueError(f"renderer gl: URDF environments are drawn by tiny only ({scene.mesh_path})")
            log.warning("renderer: %s is a URDF environment; drawn by tiny", scene.mesh_path)
            self.renderer = "tiny"
        self.client = p.connect(p.DIRECT)
        try:
            self._build()
        except Exception:
            self.close()
            raise
        self._view_proj_cache: dict[tuple[float, int, int], list[float]] = {}

    # ------------------------------------------------------------------ building

    def _build(self) -> None:
        c = self.client
        p.resetSimulation(physicsClientId=c)
        p.setGravity(0, 0, -self.settings.gravity, physicsClientId=c)
        p.setTimeStep(self.physics_dt, physicsClientId=c)
        p.setPhysicsEngineParameter(deterministicOverlappingPairs=1, physicsClientId=c)
        sc = self.scene
        add_floor = self.settings.floor if self.settings.floor is not None else sc.mesh_path is None
        if add_floor:
            self._add_floor()
        if sc.mesh_path is not None:
            self._add_mesh(sc.mesh_path)
        for i, w in enumerate(sc.walls):
            self._add_solid(w, f"wall_{i}")
        for i, o in enumerate(sc.obstacles):
            self._add_solid(o, f"obstacle_{i}")
        if self.settings.ceiling and sc.mesh_path is None:
            self._add_ceiling()

    def _texture_id(self, tex: Texture) -> int:
        """pybullet texture id for `tex`, drawing and writing the PNG once per world."""
        if tex in self._textures:
            return self._textures[tex]
        key = hashlib.sha1(f"{tex!r}|{self.settings.texture_px}".encode()).hexdigest()[:16]
        path = self._tex_dir / f"{key}.png"
        if not path.exists():
            img = texture_image(tex, self.settings.texture_px)
            cv2.imwrite(str(path), img[:, :, ::-1])  # cv2 writes BGR
        tid = p.loadTexture(str(path), physicsClientId=self.client)
        self._textures[tex] = tid
        return tid

    def _unique_name(self, name: str) -> str:
        base, k = name, 1
        while name in self._bodies:
            name = f"{base}#{k}"
            k += 1
        return name

    def _add_solid(self, sol: Solid, default_name: str) -> int:
        c = self.client
        if isinstance(sol, Box):
            col = p.createCollisionShape(p.GEOM_BOX, halfExtents=list(sol.half_extents), physicsClientId=c)
            verts, idx, uvs, normals = box_mesh(sol)
            yaw = sol.yaw
        else:
            col = p.createCollisionShape(p.GEOM_CYLINDER, radius=sol.radius, height=2 * sol.half_height, physicsClientId=c)
            seg = self.settings.cylinder_segments if sol.radius > 0.06 else max(6, self.settings.cylinder_segments // 2)
            verts, idx, uvs, normals = cylinder_mesh(sol, seg)
            yaw = 0.0
        vis = p.createVisualShape(p.GEOM_MESH, vertices=verts, indices=idx, uvs=uvs, normals=normals, physicsClientId=c)
        mass = sol.mass if sol.movable else 0.0
        body = p.createMultiBody(
            baseMass=mass, baseCollisionShapeIndex=col, baseVisualShapeIndex=vis,
            basePosition=list(sol.center), baseOrientation=p.getQuaternionFromEuler([0, 0, yaw]),
            physicsClientId=c,
        )
        p.changeVisualShape(body, -1, textureUniqueId=self._texture_id(sol.texture), rgbaColor=[1, 1, 1, 1], physicsClientId=c)
        p.changeDynamics(body, -1, lateralFriction=self.settings.object_friction, physicsClientId=c)
        if sol.movable:
            self._movable.add(body)
        self._bodies[self._unique_name(sol.name or default_name)] = body
        self._visuals.append(visual_part(body, (verts, idx, uvs, normals), texture=sol.texture, movable=sol.movable,
                                   position=sol.center, yaw=yaw))
        return body

    def _add_floor(self) -> None:
        c = self.client
        x0, y0, x1, y1 = self.scene.bounds
        margin = 1.0  # [m] floor beyond the bounds, so the outer walls stand on it
        verts, idx, uvs, normals = grid_quad(x0 - margin, y0 - margin, x1 + margin, y1 + margin, 0.0,
                                              self.scene.floor_texture.scale, up=True)
        col = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=c)
        vis = p.createVisualShape(p.GEOM_MESH, vertices=verts, indices=idx, uvs=uvs, normals=normals, physicsClientId=c)
        body = p.createMultiBody(0, col, vis, [0, 0, 0], physicsClientId=c)
        p.changeVisualShape(body, -1, textureUniqueId=self._texture_id(self.scene.floor_texture), rgbaColor=[1, 1, 1, 1], physicsClientId=c)
        p.changeDynamics(body, -1, lateralFriction=self.settings.floor_friction, physicsClientId=c)
        self._bodies["floor"] = body
        self._visuals.append(visual_part(body, (verts, idx, uvs, normals), texture=self.scene.floor_texture))

    def _add_ceiling(self) -> None:
        c = self.client
        x0, y0, x1, y1 = self.scene.bounds
        tex = self.settings.ceiling_texture
        verts, idx, uvs, normals = grid_quad(x0 - 0.5, y0 - 0.5, x1 + 0.5, y1 + 0.5, self.scene.wall_height,
                                              tex.scale, up=False)
        vis = p.createVisualShape(p.GEOM_MESH, vertices=verts, indices=idx, uvs=uvs, normals=normals, physicsClientId=c)
        body = p.createMultiBody(0, -1, vis, [0, 0, 0], physicsClientId=c)  # visual only: no collisions, no rays
        p.changeVisualShape(body, -1, textureUniqueId=self._texture_id(tex), rgbaColor=[1, 1, 1, 1], physicsClientId=c)
        self._bodies["ceiling"] = body
        self._visuals.append(visual_part(body, (verts, idx, uvs, normals), texture=tex))

    def _add_mesh(self, mesh_path: str) -> None:
        """A whole environment as one fixed body: URDF, or a triangle mesh (OBJ as pybullet reads it;
        PLY, GLB, glTF through `mesh_files`, written as an OBJ for pybullet), collided with as a
        concave triangle mesh: the collision is the mesh the camera draws."""
        c = self.client
        path = Path(mesh_path)
        if not path.exists():
            raise ValueError(f"scene.mesh_path: file not found: {mesh_path}")
        suffix = path.suffix.lower()
        if suffix != ".urdf" and suffix not in MESH_SUFFIXES:
            raise ValueError(f"scene.mesh_path: expected a .urdf or a mesh file ({', '.join(MESH_SUFFIXES)}), got {mesh_path}")
        try:  # pybullet says only "failed" (its reasons go to the C stdout): the file is named here
            if suffix == ".urdf":
                body = p.loadURDF(str(path), useFixedBase=True, physicsClientId=c)
            else:
                obj = path
                if suffix != ".obj":
                    self._mesh_data = load_mesh(path)
                    obj = self._tex_dir / f"mesh_{hashlib.sha1(str(path.resolve()).encode()).hexdigest()[:12]}.obj"
                    save_obj(self._mesh_data, obj)
                col = p.createCollisionShape(p.GEOM_MESH, fileName=str(obj), flags=p.GEOM_FORCE_CONCAVE_TRIMESH,
                                             physicsClientId=c)
                vis = p.createVisualShape(p.GEOM_MESH, fileName=str(obj), physicsClientId=c)
                body = p.createMultiBody(0, col, vis, [0, 0, 0], physicsClientId=c)
        except p.error as exc:
            raise ValueError(f"{mesh_path}: pybullet could not read it ({exc})") from None
        if body < 0:
            raise ValueError(f"scene.mesh_path: pybullet could not load {mesh_path}")
        self._bodies["mesh"] = body

    # ------------------------------------------------------------------ accessors

    def body_id(self, name: str) -> int:
        """pybullet id of a named body; ValueError naming the known ones otherwise."""
        if name not in self._bodies:
            raise ValueError(f"body name: unknown {name!r}; known: {sorted(self._bodies)[:20]}...")
        return self._bodies[name]

    def body_names(self) -> list[str]:
        return list(self._bodies)

    def movable_names(self) -> list[str]:
        return [n for n, b in self._bodies.items() if b in self._movable]

    def body_pose(self, name: str) -> tuple[float, float, float, float]:
        """(x, y, z, yaw) of a named body: [m, m, m, rad]."""
        return self.pose_of(self.body_id(name))

    def pose_of(self, body: int) -> tuple[float, float, float, float]:
        """(x, y, z, yaw) of a body's base (its centre of mass): [m, m, m, rad]."""
        pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=self.client)
        return (pos[0], pos[1], pos[2], p.getEulerFromQuaternion(orn)[2])

    @property
    def floor_id(self) -> int | None:
        return self._bodies.get("floor")

    @property
    def time(self) -> float:
        """[s] simulated time: physics steps × physics_dt."""
        return self._steps * self.physics_dt

    @property
    def robot_bodies(self) -> frozenset[int]:
        """The bodies of the robots in this world (ray-cast occupancy ignores them)."""
        return frozenset(self._robots)

    def register_robot(self, body: int) -> None:
        """Mark a body as a robot: ray casts for occupancy ignore it."""
        self._robots.add(body)

    def step_physics(self) -> None:
        """Advance physics by one physics_dt."""
        p.stepSimulation(physicsClientId=self.client)
        self._steps += 1
        self._as_built = False

    # ------------------------------------------------------------------ robots' bodies

    def add_cylinder(self, radius: float, height: float, mass: float, z: float) -> int:
        """A new upright cylinder (radius, height [m], mass [kg]) centred at (0, 0, z) [m]; its id."""
        return cylinder_body(self.client, radius, height, mass, z)

    def add_puck(self, radius: float, height: float, mass: float, z: float, inertia_z: float) -> int:
        """A new frictionless upright puck (`robot_bodies.puck_body`) centred at (0, 0, z) [m]; its id."""
        return puck_body(self.client, radius, height, mass, z, inertia_z)

    def add_freight(self, *, radius: float, height: float, ground_clearance: float, scale: float, mass: float,
                    wheel_mass: float, caster_mass: float, body_friction: float,
                    wheel_friction: float) -> FreightBody:
        """A new Freight base at geometry `scale` standing at the origin (`robot_bodies.freight_body`)."""
        return freight_body(self.client, radius=radius, height=height, ground_clearance=ground_clearance,
                            scale=scale, mass=mass, wheel_mass=wheel_mass, caster_mass=caster_mass,
                            body_friction=body_friction, wheel_friction=wheel_friction)

    def remove_body(self, body: int) -> None:
        """Take a body out of the world."""
        p.removeBody(body, physicsClientId=self.client)

    def place(self, body: int, x: float, y: float, z: float, yaw: float = 0.0) -> None:
        """Put a body's base at (x, y, z) [m] facing yaw [rad] about +z, upright; its velocity is kept."""
        p.resetBasePositionAndOrientation(body, [x, y, z], [0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)],
                                          physicsClientId=self.client)

    def stop(self, body: int) -> None:
        """Bring a body's base to rest: zero linear and angular velocity."""
        p.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0], physicsClientId=self.client)

    def rest_joint(self, body: int, joint: int) -> None:
        """Put a joint at angle 0, at rest."""
        p.resetJointState(body, joint, 0.0, 0.0, physicsClientId=self.client)

    def velocity_of(self, body: int) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """(linear [m/s], angular [rad/s]) velocity of a body's base, in the world frame."""
        return p.getBaseVelocity(body, physicsClientId=self.client)

    def motion_of(self, body: int) -> tuple[tuple[float, float, float, float], tuple[float, float, float],
                                            tuple[float, float, float]]:
        """`pose_of` and `velocity_of` of a body's base, read together: ((x, y, z, yaw), linear,
        angular) [m, rad, m/s, rad/s]."""
        pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=self.client)
        lin, ang = p.getBaseVelocity(body, physicsClientId=self.client)
        return (pos[0], pos[1], pos[2], p.getEulerFromQuaternion(orn)[2]), lin, ang

    def link_masses(self, body: int) -> list[float]:
        """[kg] the mass of each link of a body as simulated, the base first."""
        c = self.client
        links = range(-1, p.getNumJoints(body, physicsClientId=c))
        return [p.getDynamicsInfo(body, link, physicsClientId=c)[0] for link in links]

    def base_inertia(self, body: int) -> tuple[float, float, float]:
        """[kg m²] the principal moments of inertia of a body's base as simulated."""
        return tuple(p.getDynamicsInfo(body, -1, physicsClientId=self.client)[2])  # type: ignore[return-value]

    def set_wheel_velocities(self, body: int, velocities: dict[int, float], max_force: float) -> None:
        """Set each wheel joint's velocity motor (joint index → target [rad/s]), in the order given,
        with at most `max_force` [N m]; the motors hold their targets across physics steps."""
        for joint, velocity in velocities.items():
            p.setJointMotorControl2(body, joint, p.VELOCITY_CONTROL, targetVelocity=velocity,
                                    force=max_force, physicsClientId=self.client)

    def push(self, body: int, force: list[float], at: list[float]) -> None:
        """Apply `force` [N] (world frame) to a body's base at the point `at` [m], for the next
        physics step only (pybullet clears external forces after a step)."""
        p.applyExternalForce(body, -1, force, at, p.WORLD_FRAME, physicsClientId=self.client)

    def twist(self, body: int, torque: list[float]) -> None:
        """Apply `torque` [N m] (world frame) to a body's base, for the next physics step only."""
        p.applyExternalTorque(body, -1, torque, p.WORLD_FRAME, physicsClientId=self.client)

    def update_contacts(self) -> None:
        """Recompute the contacts at the bodies' current placement without stepping physics (so
        that `contact_points` sees a body just `place`d)."""
        p.performCollisionDetection(physicsClientId=self.client)

    def contact_points(self, body: int) -> list[Contact]:
        """The contacts of a body with any other, as of the last physics step or `update_contacts`."""
        return [Contact._make(cp) for cp in p.getContactPoints(bodyA=body, physicsClientId=self.client)]

    # ------------------------------------------------------------------ camera

    def render(self, x: float, y: float, z: float, yaw: float, fov_deg: float = 90.0,
               width: int = 64, height: int = 64, pitch: float = 0.0) -> np.ndarray:
        """A camera frame from (x, y, z) [m] looking along yaw [rad] (counter-clockwise from +x),
        tilted up by pitch [rad]. fov_deg is the vertical field of view; for a square image the
        horizontal one is the same. Returns (height, width, 3) uint8 RGB, row 0 at the top."""
        if width < 1 or height < 1:
            raise ValueError(f"render size: expected positive width and height, got {width}×{height}")
        cache = self._render_cache if self._as_built else None
        if cache is not None:
            key = (float(x), float(y), float(z), float(yaw), float(fov_deg), int(width), int(height), float(pitch))
            stored = cache.get(key)
            if stored is not None:
                return stored
        image = self._render(x, y, z, yaw, fov_deg, width, height, pitch)
        if cache is not None:
            cache.put(key, image)
        return image

    def _camera_matrices(self, x: float, y: float, z: float, yaw: float, fov_deg: float, width: int, height: int,
                         pitch: float) -> tuple[list[float], list[float]]:
        """pybullet's view and projection matrices (column-major, OpenGL's conventions) of a
        camera: the one definition of the camera for both renderers."""
        cp, sp = math.cos(pitch), math.sin(pitch)
        # The tiny renderer drops triangles with a vertex exactly in the eye's plane (w = 0),
        # which happens at round coordinates (robot on a floor-tile edge): move the eye a
        # hair forward, off any round number.
        x += _EYE_NUDGE * math.cos(yaw)
        y += _EYE_NUDGE * math.sin(yaw)
        target = [x + cp * math.cos(yaw), y + cp * math.sin(yaw), z + sp]
        view = p.computeViewMatrix([x, y, z], target, [-sp * math.cos(yaw), -sp * math.sin(yaw), cp], physicsClientId=self.client)
        key = (float(fov_deg), width, height)
        proj = self._view_proj_cache.get(key)
        if proj is None:
            proj = p.computeProjectionMatrixFOV(fov_deg, width / height, self.settings.near, self.settings.far, physicsClientId=self.client)
            self._view_proj_cache[key] = proj
        return view, proj

    def _render(self, x: float, y: float, z: float, yaw: float, fov_deg: float, width: int, height: int,
                pitch: float) -> np.ndarray:
        view, proj = self._camera_matrices(x, y, z, yaw, fov_deg, width, height, pitch)
        if self.renderer == "gl":
            return self.gl_camera().render(view, proj, width, height)
        s = self.settings
        _, _, rgba, _, _ = p.getCameraImage(
            width, height, view, proj, renderer=p.ER_TINY_RENDERER, flags=p.ER_NO_SEGMENTATION_MASK,
            shadow=0, lightDirection=list(s.light_direction), lightAmbientCoeff=s.ambient,
            lightDiffuseCoeff=s.diffuse, lightSpecularCoeff=s.specular, physicsClientId=self.client,
        )
        return np.ascontiguousarray(np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3])

    def segmentation(self, x: float, y: float, z: float, yaw: float, fov_deg: float = 90.0,
                     width: int = 64, height: int = 64, pitch: float = 0.0,
                     renderer: str | None = None) -> np.ndarray:
        """(height, width) int: the body id seen in each pixel of the camera `render` would use,
        −1 where no body is; drawn by `renderer` ("gl" | "tiny", default this world's). For
        checking that both renderers see the same surfaces in the same pixels."""
        view, proj = self._camera_matrices(x, y, z, yaw, fov_deg, width, height, pitch)
        if (renderer or self.renderer) == "gl":
            return self.gl_camera().segmentation(view, proj, width, height)
        s = self.settings
        _, _, _, _, seg = p.getCameraImage(
            width, height, view, proj, renderer=p.ER_TINY_RENDERER, shadow=0,
            lightDirection=list(s.light_direction), physicsClientId=self.client,
        )
        seg = np.asarray(seg, dtype=np.int64).reshape(height, width)
        return np.where(seg >= 0, seg & ((1 << 24) - 1), -1)  # the body id (the link is in bits 24+)

    def gl_camera(self):
        """This world's GL camera (`gl_camera.GLCamera`), built at its first use in this process."""
        if self._gl_camera is None:
            from simhost.world.gl_camera import GLCamera, Lighting

            s = self.settings
            parts = list(self._visuals)
            mesh = self._environment_part()
            if mesh is not None:
                parts.append(mesh)
            self._gl_camera = GLCamera(parts, Lighting(s.light_direction, s.ambient, s.diffuse), s.texture_px,
                                       self._poses)
        return self._gl_camera

    def _environment_part(self) -> VisualPart | None:
        """The environment mesh as the GL camera draws it (read with trimesh, even an OBJ)."""
        if self.scene.mesh_path is None or "mesh" not in self._bodies:
            return None
        if self._mesh_data is None:
            self._mesh_data = load_mesh(self.scene.mesh_path)
        m = self._mesh_data
        return VisualPart(body=self._bodies["mesh"], vertices=m.vertices, indices=m.faces, normals=m.normals,
                          uvs=m.uvs, image=m.image, colors=m.colors)

    def visual_parts(self) -> list[VisualPart]:
        """What the bodies built from the scene's solids, floor and ceiling look like (the GL
        camera's geometry; a mesh environment is read from its file instead)."""
        return list(self._visuals)

    def _poses(self, bodies) -> list:
        return [p.getBasePositionAndOrientation(b, physicsClientId=self.client) for b in bodies]

    # ------------------------------------------------------------------ rays

    def ray_test(self, starts: np.ndarray, ends: np.ndarray,
                 progress: Callable[[int], None] | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Batched ray casts. starts, ends: (n, 3) [m]. Returns (body id (n,) int, −1 = no hit,
        hit fraction (n,), hit position (n, 3)). Robots are reported like any body. `progress`:
        called with the number of rays of each batch cast."""
        starts = np.asarray(starts, dtype=np.float64).reshape(-1, 3)
        ends = np.asarray(ends, dtype=np.float64).reshape(-1, 3)
        n = len(starts)
        ids = np.full(n, -1, dtype=np.int64)
        frac = np.ones(n)
        pos = np.zeros((n, 3))
        for a in range(0, n, _MAX_RAYS):
            b = min(n, a + _MAX_RAYS)
            res = p.rayTestBatch(starts[a:b].tolist(), ends[a:b].tolist(), physicsClientId=self.client)
            if len(res) != b - a:
                raise RuntimeError(f"ray_test: pybullet returned {len(res)} results for {b - a} rays")
            ids[a:b] = [r[0] for r in res]
            frac[a:b] = [r[2] for r in res]
            pos[a:b] = [r[3] for r in res]
            if progress is not None:
                progress(b - a)
        return ids, frac, pos

    # ------------------------------------------------------------------ state

    def save_state(self) -> int:
        """Snapshot every body's pose and velocity (e.g. the chairs before a trial pushes them)."""
        state = p.saveState(physicsClientId=self.client)
        if self._as_built:
            self._states_as_built.add(state)
        return state

    def restore_state(self, state_id: int) -> None:
        """Put every body back as it was at `save_state`, so each trial starts from one world."""
        p.restoreState(stateId=state_id, physicsClientId=self.client)
        self._as_built = state_id in self._states_as_built

    # ------------------------------------------------------------------ lifetime

    def close(self) -> None:
        """Disconnect pybullet and remove the temporary texture directory. Idempotent."""
        if getattr(self, "_gl_camera", None) is not None:
            self._gl_camera.release()
            self._gl_camera = None
        if getattr(self, "client", None) is not None and p.isConnected(physicsClientId=self.client):
            p.disconnect(physicsClientId=self.client)
        self.client = None  # type: ignore[assignment]
        if self._own_dir:
            shutil.rmtree(self._tex_dir, ignore_errors=True)

    def __enter__(self) -> "World":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:
            pass


def mesh_bounds(mesh_path: str | Path, margin: float = 0.0) -> tuple[float, float, float, float]:
    """(x_min, y_min, x_max, y_max) [m] of a URDF or OBJ environment, from pybullet's AABB, grown by
    `margin` [m]: the floor extent of a scene given as a mesh alone."""
    probe = Scene(scene_id="mesh-bounds", seed=0, bounds=(-1.0, -1.0, 1.0, 1.0),
                  floor_texture=Texture("solid", ((128, 128, 128),)), mesh_path=str(mesh_path))
    with World(probe, WorldSettings(floor=False, ceiling=False)) as world:
        body = world.body_id("mesh")
        c = world.client
        lows, highs = [], []
        for link in range(-1, p.getNumJoints(body, physicsClientId=c)):
            lo, hi = p.getAABB(body, link, physicsClientId=c)
            lows.append(lo)
            highs.append(hi)
    lo = np.min(np.asarray(lows), axis=0)
    hi = np.max(np.asarray(highs), axis=0)
    if not (hi[0] > lo[0] and hi[1] > lo[1]):
        raise ValueError(f"{mesh_path}: the mesh has no floor extent (AABB {lo.tolist()} … {hi.tolist()})")
    return (float(lo[0] - margin), float(lo[1] - margin), float(hi[0] + margin), float(hi[1] + margin))
