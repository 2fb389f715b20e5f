"""A kinematic robot in a 2D world of rectangles, with a ray-cast camera: a body with no physics
engine, for fast tests of the controller over the protocol and as a small example of what a
body must do. Both motor kinds (discrete actions, normalised velocities) and sliding collisions,
and the senses of `simhost.senses` (what the robot measures apart from what the world is) as the
pybullet bodies have them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from protocol.capture import Capture
from protocol.messages import CONTROL_HZ, Collision, Command
from protocol.motors import DEFAULT_MOTOR, DISCRETE_MODE, motor_kind
from simhost.senses.actuation import CommandDelay, DiscreteActuation
from protocol.declared_senses import DeclaredSenses
from simhost.senses.robot_senses import RobotSenses, Truth
from simhost.senses.settings import SenseSettings
from simhost.world.camera import CameraSettings

Rect = tuple[float, float, float, float]  # [m] (x_min, y_min, x_max, y_max)


@dataclass(frozen=True)
class KinematicSettings:
    motor: str = DEFAULT_MOTOR  # a registered kind; its command mode says how it moves
    radius: float = 0.1  # [m]
    forward_step: float = 0.25  # [m] discrete mode: forward
    turn_step_deg: float = 10.0  # [deg] discrete mode: a turn
    max_linear: float = 0.6  # [m/s] velocity mode at linear = 1
    max_angular: float = 3.0  # [rad/s] velocity mode at angular = 1
    control_hz: float = CONTROL_HZ  # [Hz] one step per frame
    camera: CameraSettings = field(default_factory=CameraSettings)
    camera_height: float = 0.5  # [m]
    wall_height: float = 2.0  # [m]
    collision_shortfall: float = 0.01  # [m] actual short of intended by more than this = collision
    senses: SenseSettings = field(default_factory=SenseSettings)  # ideal: the body reports the truth
    seed: int = 0  # the senses' run seed

    def __post_init__(self) -> None:
        motor_kind(self.motor)  # ValueError for a kind this process does not know
        self.senses.check_motor(self.motor)


def room_with_obstacle(size: float = 6.0, obstacle: Rect | None = (2.6, 1.6, 3.0, 4.4)) -> tuple[Rect, ...]:
    """A square room (walls 0.1 m thick) with an optional block in the middle."""
    t = 0.1
    walls = ((-t, -t, size + t, 0.0), (-t, size, size + t, size + t), (-t, 0.0, 0.0, size), (size, 0.0, size + t, size))
    return walls + ((obstacle,) if obstacle else ())


class KinematicRobot:
    """Satisfies `simhost.task.trial.Body`."""

    def __init__(self, rects: tuple[Rect, ...], settings: KinematicSettings = KinematicSettings()) -> None:
        self.settings = settings
        self.motor = settings.motor
        self.control_hz = settings.control_hz
        self._discrete = motor_kind(settings.motor).mode == DISCRETE_MODE
        self.rects = np.asarray(rects, dtype=np.float64).reshape(-1, 4)
        self.x = self.y = self.yaw = 0.0
        self.collision = Collision(hit=False)
        n = len(self.rects)
        # A distinct stripe frequency and colour per rectangle so that views differ.
        rng = np.random.default_rng(12345)
        self._colours = rng.integers(40, 255, size=(n, 3)).astype(np.float32)
        self._freq = rng.uniform(1.5, 6.0, size=n)
        c = settings.camera
        self._ray_offsets = np.radians(c.fov_deg) * (0.5 - (np.arange(c.width) + 0.5) / c.width)
        self._rows = (np.arange(c.height) + 0.5 - c.height / 2) / (c.height / 2)  # +1 = bottom

        self._senses = RobotSenses(settings.senses, 2.0 * settings.radius, 1.0 / settings.control_hz, settings.seed)
        self._executed = DiscreteActuation(settings.senses.actuation)
        self._delay = CommandDelay(settings.senses.actuation)
        self._drove: float | None = None

    def reset(self, x: float, y: float, yaw: float, episode: str = "", trial: int = 1) -> None:
        self.x, self.y, self.yaw = float(x), float(y), float(yaw)
        self.collision = Collision(hit=False)
        self._executed.reset(self.settings.seed, episode, trial)
        self._delay.reset()
        self._senses.reset(self.truth(), self.render(), episode, trial)

    # --- motion ----------------------------------------------------------------------------------

    def _free(self, x: float, y: float) -> bool:
        r = self.settings.radius
        cx = np.clip(x, self.rects[:, 0], self.rects[:, 2])
        cy = np.clip(y, self.rects[:, 1], self.rects[:, 3])
        return bool(np.all((cx - x) ** 2 + (cy - y) ** 2 > r * r))

    def _move(self, dx: float, dy: float, sliding: bool = True) -> None:
        """Move by (dx, dy), sliding along what blocks it (or, `sliding` off, stopping before it);
        a collision when short of intended, its direction the shortfall's (sliding off: the
        normal of what stopped it)."""
        intended = (self.x + dx, self.y + dy)
        x, y = self.x, self.y
        for _ in range(8):  # sub-steps so thin walls are not tunnelled through
            for cand in ((x + dx / 8, y + dy / 8), (x + dx / 8, y), (x, y + dy / 8))[:3 if sliding else 1]:
                if self._free(*cand):
                    x, y = cand
                    break
        shortfall = (x - intended[0], y - intended[1])
        if math.hypot(*shortfall) > self.settings.collision_shortfall:
            direction = math.atan2(shortfall[1], shortfall[0]) if sliding else self._normal(x + dx / 8, y + dy / 8)
            self.collision = Collision(hit=True, direction=direction)
        self.x, self.y = x, y

    def _normal(self, x: float, y: float) -> float:
        """[rad] the direction from the nearest obstacle's surface to (x, y), a blocked position."""
        cx = np.clip(x, self.rects[:, 0], self.rects[:, 2])
        cy = np.clip(y, self.rects[:, 1], self.rects[:, 3])
        i = int(np.argmin((cx - x) ** 2 + (cy - y) ** 2))
        return math.atan2(y - cy[i], x - cx[i])

    def step(self, command: Command | None) -> None:
        self._drove = None  # the discrete step's translation direction (relative to the heading), set by _act
        self._act(command)
        self._senses.step(self.truth(), self.render(), self._drove)

    def _act(self, command: Command | None) -> None:
        s = self.settings
        actuation = s.senses.actuation
        self.collision = Collision(hit=False)
        if self._discrete:
            action = "stop" if command is None else command.action
            forward = s.forward_step if action == "forward" else 0.0
            turn = {"left": 1.0, "right": -1.0}.get(action or "", 0.0) * math.radians(s.turn_step_deg)
            step = self._executed.step(forward, turn)  # exact with `ideal` actuation
            self._drove = math.atan2(step.left, step.forward) if (step.forward or step.left) else 0.0
            if step.forward or step.left:
                c, n = math.cos(self.yaw), math.sin(self.yaw)
                self._move(step.forward * c - step.left * n, step.forward * n + step.left * c, actuation.sliding)
            if step.turn:
                self.yaw = math.remainder(self.yaw + step.turn, math.tau)
            return
        stopped = command is None or command.action == "stop"
        linear, angular = self._delay.apply(*((0.0, 0.0) if stopped else (command.linear, command.angular)))
        if stopped and linear == 0.0 and angular == 0.0:
            return  # the motors stand
        dt = 1.0 / s.control_hz
        self.yaw = math.remainder(self.yaw + angular * s.max_angular * dt, math.tau)
        distance = linear * s.max_linear * dt
        self._move(distance * math.cos(self.yaw), distance * math.sin(self.yaw))

    # --- camera ----------------------------------------------------------------------------------

    def render(self) -> np.ndarray:
        """RGB (h, w, 3) uint8: one ray per column against every rectangle (slab test)."""
        s, c = self.settings, self.settings.camera
        angles = self.yaw + self._ray_offsets
        dx, dy = np.cos(angles)[:, None], np.sin(angles)[:, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            tx1 = (self.rects[:, 0] - self.x) / dx
            tx2 = (self.rects[:, 2] - self.x) / dx
            ty1 = (self.rects[:, 1] - self.y) / dy
            ty2 = (self.rects[:, 3] - self.y) / dy
        t_near = np.maximum(np.minimum(tx1, tx2), np.minimum(ty1, ty2))
        t_far = np.minimum(np.maximum(tx1, tx2), np.maximum(ty1, ty2))
        t_near = np.where((t_far >= t_near) & (t_near > 1e-6), t_near, np.inf)
        hit = np.argmin(t_near, axis=1)
        dist = t_near[np.arange(c.width), hit]
        dist = np.where(np.isfinite(dist), dist, 100.0)
        hx = self.x + dist * dx[:, 0]
        hy = self.y + dist * dy[:, 0]
        u = hx + hy  # position along the surface, enough for a stripe pattern
        stripes = 0.55 + 0.45 * (np.sin(u * self._freq[hit] * math.tau) > 0)
        depth = dist * np.cos(self._ray_offsets)  # perpendicular distance: no fisheye
        focal = (c.height / 2) / math.tan(math.radians(c.fov_deg) / 2)
        top = c.height / 2 - focal * (s.wall_height - s.camera_height) / depth
        bottom = c.height / 2 + focal * s.camera_height / depth
        rows = np.arange(c.height)[:, None] + 0.5
        wall = (rows >= top[None, :]) & (rows <= bottom[None, :])
        shade = np.clip(1.5 / (1.0 + 0.15 * depth), 0.3, 1.0)
        wall_rgb = self._colours[hit] * (stripes * shade)[:, None]  # (w, 3)
        floor = np.array([90.0, 80.0, 70.0]) * (0.5 + 0.5 * np.clip(self._rows, 0, 1))[:, None]  # (h, 3)
        ceiling = np.array([200.0, 200.0, 210.0])
        image = np.where(rows[..., None] > c.height / 2, floor[:, None, :], ceiling)
        image = np.where(wall[..., None], wall_rgb[None, :, :], image)
        return np.clip(image, 0, 255).astype(np.uint8)

    def sense(self) -> Capture:
        """What the robot measures now (the frame's content)."""
        return self._senses.latest

    @property
    def declared_senses(self) -> DeclaredSenses:
        """What this body declares it senses (`EpisodeStart.senses`), in a robot adapter's words."""
        return self._senses.declared

    def truth(self) -> Truth:
        """The world as it is now: the true pose and the true contact of the last step."""
        return Truth(self.x, self.y, self.yaw, self.collision)
