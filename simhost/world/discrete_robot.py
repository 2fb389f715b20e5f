"""The discrete robot (Habitat-like; docs/model.md, "Robots"; the paper's Table 1): a 0.2 m cylinder,
camera at 1.5 m; actions forward 0.25 m, left +10°, right −10°, stop, all instantaneous. A blocked move
slides along the obstacle. Collision = actual displacement falls short of the intended one by more
than 1 cm, direction γ_c = direction of (actual − intended), which points away from the obstacle.
`execute` runs an action through an actuation model instead (`simhost.senses.actuation`: the
executed step is noisy, and with sliding off the robot stops at the contact, γ_c its normal).

Usage::

    robot = DiscreteRobot(world, DiscreteSettings(), seed=0)
    robot.reset(x, y, yaw)
    robot.apply(MotorCommand(action="forward"))
    state = robot.step()
    frame = robot.render()
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from simhost.senses.actuation import DiscreteActuation
from simhost.world.engine import World
from simhost.world.robot_state import Action, Collision, MotorCommand, RobotState, wrap_heading


@dataclass(frozen=True)
class DiscreteSettings:
    """Habitat's default cylinder agent (docs/model.md, Robots)."""

    chassis: str = "cylinder"  # the build (a label for records): Habitat's cylinder agent
    radius: float = 0.1  # [m] footprint diameter 0.2 m
    height: float = 1.5  # [m] top of the collision cylinder
    ground_clearance: float = 0.02  # [m] bottom of the collision cylinder, off the floor
    camera_height: float = 1.5  # [m]
    forward_step: float = 0.25  # [m] per "forward"
    turn_step: float = math.radians(10.0)  # [rad] per "left" / "right"
    collision_threshold: float = 0.01  # [m] |actual − intended| above this is a collision
    sub_step: float = 0.05  # [m] a move is resolved in pieces no longer than this (no tunnelling)
    depenetration_iterations: int = 6  # push-outs per piece before giving the piece up
    skin: float = 1e-4  # [m] extra push-out so the cylinder ends just clear of the surface


    @property
    def wheelbase(self) -> float:
        """[m] the wheel separation odometry assumes: a differential drive across the footprint."""
        return 2.0 * self.radius


DISCRETE_CHASSIS = ("cylinder",)  # `discrete_chassis`: Habitat's cylinder agent


def discrete_chassis(name: str, **overrides: object) -> DiscreteSettings:
    """The named discrete-robot build ("cylinder": Habitat's agent, the only one), with `overrides`."""
    if name not in DISCRETE_CHASSIS:
        raise ValueError(f"discrete chassis: expected one of {DISCRETE_CHASSIS}, got {name!r}")
    return replace(DiscreteSettings(), **overrides)  # type: ignore[arg-type]


class DiscreteRobot:
    """Habitat-like discrete-action robot. Kinematic: moves are resolved geometrically against
    the scene's collision shapes (walls, furniture, meshes alike); movable objects are treated
    as fixed, like everything in Habitat.

    Sliding: a move is cut into pieces ≤ `sub_step`; after each piece the cylinder is pushed
    out of any penetration along the contact normal (horizontal part), deepest contact first.
    What is left of the piece is its component tangent to the obstacle, so the robot slides
    along walls, as Habitat's navmesh does.
    """

    def __init__(self, world: World, settings: DiscreteSettings = DiscreteSettings(), seed: int = 0) -> None:
        """`seed`: the robot's random stream (this robot's motion has no noise: unused)."""
        if settings.radius <= 0 or settings.height <= settings.ground_clearance:
            raise ValueError(f"DiscreteSettings: expected radius > 0 and height > ground_clearance, got {settings}")
        self.world = world
        self.settings = settings
        half = (settings.height - settings.ground_clearance) / 2
        self._z = settings.ground_clearance + half
        # dynamic (mass > 0) so that pybullet reports its contacts with static bodies; the
        # world is never stepped while this robot drives, so gravity does not move it
        self.body = world.add_cylinder(settings.radius, 2 * half, 1.0, self._z)
        world.register_robot(self.body)
        self._ignore = {b for b in (world.floor_id,) if b is not None}
        self._x, self._y, self._yaw = 0.0, 0.0, 0.0
        self._action: Action = "stop"
        self.drove = 0.0  # [rad] the last step's translation direction, relative to the heading before it

    # ------------------------------------------------------------------ interface

    def reset(self, x: float, y: float, yaw: float, seed: int | None = None) -> RobotState:
        """Place the robot at (x, y) [m] facing yaw [rad]; no collision check. `seed`: as the
        constructor's (unused)."""
        self._x, self._y, self._yaw = float(x), float(y), wrap_heading(float(yaw))
        self._place(self._x, self._y)
        self._action = "stop"
        return self._state(Collision(), (0.0, 0.0), (0.0, 0.0), MotorCommand(action="stop"))

    def apply(self, command: MotorCommand) -> None:
        """Queue the action for the next `step()`; a command without an action means stop."""
        self._action = command.action if command.action is not None else "stop"

    def step(self) -> RobotState:
        """Execute the queued action (once; the queue then falls back to stop)."""
        action, self._action = self._action, "stop"
        self.drove = 0.0
        s = self.settings
        intended = (0.0, 0.0)
        actual = (0.0, 0.0)
        if action == "left":
            self._yaw = wrap_heading(self._yaw + s.turn_step)
        elif action == "right":
            self._yaw = wrap_heading(self._yaw - s.turn_step)
        elif action == "forward":
            intended = (s.forward_step * math.cos(self._yaw), s.forward_step * math.sin(self._yaw))
            nx, ny = self._slide(self._x, self._y, intended)
            actual = (nx - self._x, ny - self._y)
            self._x, self._y = nx, ny
        collision = self._collision(intended, actual)
        return self._state(collision, intended, actual, MotorCommand(action=action))

    def execute(self, action: Action, actuation: DiscreteActuation, sliding: bool) -> RobotState:
        """Execute `action` as `actuation` says the motors do it: the executed step (translation in
        the robot's frame, then the turn), sliding along what blocks it or, with `sliding` off,
        stopping at the contact (a robot whose bump sensor stops it; the collision's direction is
        then the contact's normal, pointing away from the obstacle)."""
        s = self.settings
        forward = s.forward_step if action == "forward" else 0.0
        turn = {"left": s.turn_step, "right": -s.turn_step}.get(action, 0.0)
        step = actuation.step(forward, turn)
        self.drove = math.atan2(step.left, step.forward) if (step.forward or step.left) else 0.0
        c, n = math.cos(self._yaw), math.sin(self._yaw)
        intended = (step.forward * c - step.left * n, step.forward * n + step.left * c)
        normal: tuple[float, float] | None = None
        if intended != (0.0, 0.0):
            if sliding:
                nx, ny = self._slide(self._x, self._y, intended)
            else:
                nx, ny, normal = self._stop_at_contact(self._x, self._y, intended)
        else:
            nx, ny = self._x, self._y
        actual = (nx - self._x, ny - self._y)
        self._x, self._y = nx, ny
        self._yaw = wrap_heading(self._yaw + step.turn)
        self._action = "stop"
        collision = self._collision(intended, actual)
        if collision.hit and normal is not None:
            collision = Collision(hit=True, direction=math.atan2(normal[1], normal[0]), force=0.0)
        return self._state(collision, intended, actual, MotorCommand(action=action))

    def pose(self) -> tuple[float, float, float]:
        """(x [m], y [m], heading [rad])."""
        return (self._x, self._y, self._yaw)

    def camera_pose(self) -> tuple[float, float, float, float]:
        """(x, y, z, yaw) of the camera: [m, m, m, rad]."""
        return (self._x, self._y, self.settings.camera_height, self._yaw)

    def render(self, width: int = 64, height: int = 64, fov_deg: float = 90.0) -> np.ndarray:
        """The front camera frame, (height, width, 3) uint8 RGB."""
        return self.world.render(*self.camera_pose(), fov_deg=fov_deg, width=width, height=height)

    # ------------------------------------------------------------------ geometry

    def remove(self) -> None:
        """Take the robot's body out of the world (one robot per world is the intended use)."""
        self.world.remove_body(self.body)

    def _place(self, x: float, y: float) -> None:
        self.world.place(self.body, x, y, self._z)

    def _deepest_contact(self) -> tuple[float, float, float] | None:
        """(depth [m] > 0, normal x, normal y) of the deepest penetration at the current
        placement, normal horizontal and pointing from the obstacle to the robot; None if clear."""
        self.world.update_contacts()
        best: tuple[float, float, float] | None = None
        for cp in self.world.contact_points(self.body):
            other = cp.body_b if cp.body_a == self.body else cp.body_a
            if other in self._ignore:
                continue
            depth = -cp.distance
            if depth <= 1e-5:
                continue
            nx, ny = cp.normal_on_b[0], cp.normal_on_b[1]
            if cp.body_a != self.body:  # normal is on B pointing to A; flip if we are B
                nx, ny = -nx, -ny
            norm = math.hypot(nx, ny)
            if norm < 1e-6:
                continue  # a purely vertical contact (floor-like): not a horizontal block
            if best is None or depth > best[0]:
                best = (depth, nx / norm, ny / norm)
        return best

    def _slide(self, x: float, y: float, move: tuple[float, float]) -> tuple[float, float]:
        """Where the robot ends after trying `move` [m] from (x, y), sliding along obstacles."""
        s = self.settings
        length = math.hypot(*move)
        n = max(1, math.ceil(length / s.sub_step - 1e-9))
        dx, dy = move[0] / n, move[1] / n
        for _ in range(n):
            tx, ty = x + dx, y + dy
            for _it in range(s.depenetration_iterations):
                self._place(tx, ty)
                contact = self._deepest_contact()
                if contact is None:
                    x, y = tx, ty
                    break
                depth, nx, ny = contact
                tx += nx * (depth + s.skin)
                ty += ny * (depth + s.skin)
            else:
                break  # wedged: keep the last clear position and stop this move
        self._place(x, y)
        return x, y

    def _stop_at_contact(self, x: float, y: float, move: tuple[float, float]
                         ) -> tuple[float, float, tuple[float, float] | None]:
        """Where the robot stops trying `move` [m] from (x, y) without sliding: just short of the
        first contact along the move (bisected to 1 mm), and that contact's normal (None: clear)."""
        s = self.settings
        length = math.hypot(*move)
        n = max(1, math.ceil(length / s.sub_step - 1e-9))
        dx, dy = move[0] / n, move[1] / n
        normal: tuple[float, float] | None = None
        for _ in range(n):
            self._place(x + dx, y + dy)
            contact = self._deepest_contact()
            if contact is None:
                x, y = x + dx, y + dy
                continue
            normal = (contact[1], contact[2])
            low, high = 0.0, 1.0  # the clear and the blocked fraction of this piece
            while (high - low) * length / n > 1e-3:
                mid = (low + high) / 2
                self._place(x + mid * dx, y + mid * dy)
                hit = self._deepest_contact()
                if hit is None:
                    low = mid
                else:
                    high, normal = mid, (hit[1], hit[2])
            x, y = x + low * dx, y + low * dy
            break
        self._place(x, y)
        return x, y, normal

    def _collision(self, intended: tuple[float, float], actual: tuple[float, float]) -> Collision:
        ex, ey = actual[0] - intended[0], actual[1] - intended[1]
        if math.hypot(ex, ey) > self.settings.collision_threshold:
            return Collision(hit=True, direction=math.atan2(ey, ex), force=0.0)
        return Collision()

    def _state(self, collision: Collision, intended: tuple[float, float], actual: tuple[float, float],
               motor: MotorCommand) -> RobotState:
        return RobotState(self._x, self._y, self._yaw, collision, intended, actual, 0.0, 0.0, motor)
