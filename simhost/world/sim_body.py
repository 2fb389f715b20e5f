"""A pybullet robot in a scene as a protocol body (`simhost.task.trial.Body`): maps wire commands to
motor commands, and camera + odometry + collision to what a frame carries.

Its settings are carried whole from the command line to the physics: the motor kind, the robot's
own settings (`simhost.world.motors.SimMotor.settings`: footprint, motion, collision sensing, motor
noise), the camera, the world (physics and control rates, renderer) and the senses
(`simhost.senses`: what the robot measures, apart from what the world is). `sense()` is the
measurement, the frame's content; `truth()` is the world as it is, which the trial scores.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from protocol.capture import Capture
from protocol.messages import Collision, Command
from protocol.motors import DEFAULT_MOTOR, DISCRETE_MODE
from simhost.senses.actuation import CommandDelay, DiscreteActuation
from protocol.declared_senses import DeclaredSenses
from simhost.senses.robot_senses import RobotSenses, Truth
from simhost.senses.settings import SenseSettings, senses_from_dict
from simhost.world.motors import sim_motor
from simhost.world.camera import CameraSettings
from simhost.world.robot_state import MotorCommand
from simhost.world.scene_model import Scene, Texture
from simhost.world.engine import World, WorldSettings, check_rates
from simhost.world.render_cache import RenderCache


_BLIND = np.zeros((1, 1, 3), np.uint8)  # the frame of a body without a camera (read-only)
_BLIND.flags.writeable = False


@dataclass(frozen=True)
class SimBodySettings:
    """One simulated robot, whole (module doc)."""

    motor: str = DEFAULT_MOTOR  # a registered kind (`simhost.world.motors`)
    robot: Any = None  # the kind's robot settings (`sim_motor(motor).settings`); None: its defaults
    camera: CameraSettings = field(default_factory=CameraSettings)
    world: WorldSettings = field(default_factory=WorldSettings)
    senses: SenseSettings = field(default_factory=SenseSettings)  # ideal: the body reports the truth
    seed: int = 0  # the robot's random stream at the first reset (reset k: seed + k − 1): motor noise; the senses' run seed

    def __post_init__(self) -> None:
        record = sim_motor(self.motor)  # ValueError for an unknown kind
        if self.robot is not None and not isinstance(self.robot, record.settings):
            raise ValueError(f"robot: expected {record.settings.__name__} for the {self.motor} robot,"
                             f" got {type(self.robot).__name__}")
        for name, kind in (("camera", CameraSettings), ("world", WorldSettings), ("senses", SenseSettings)):
            if not isinstance(getattr(self, name), kind):
                raise ValueError(f"{name}: expected {kind.__name__}, got {type(getattr(self, name)).__name__}")
        check_rates(self.world.physics_hz, self.world.control_hz)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed: expected a whole number ≥ 0, got {self.seed!r}")
        self.senses.check_motor(self.motor)

    def robot_settings(self) -> Any:
        """The robot's settings: the ones given, else the kind's defaults."""
        return self.robot if self.robot is not None else sim_motor(self.motor).default_settings()

    def to_dict(self) -> dict:
        """Plain data (JSON-ready) that `from_dict` turns back into these settings."""
        return {"motor": self.motor, "robot": None if self.robot is None else dataclasses.asdict(self.robot),
                "camera": dataclasses.asdict(self.camera), "world": _world_dict(self.world),
                "senses": self.senses.to_dict(), "seed": self.seed}

    @classmethod
    def from_dict(cls, d: dict) -> SimBodySettings:
        record = sim_motor(d["motor"])
        robot = None if d["robot"] is None else record.settings(**d["robot"])
        senses = senses_from_dict(d["senses"]) if "senses" in d else SenseSettings()  # none: made before senses
        return cls(motor=d["motor"], robot=robot, camera=CameraSettings(**d["camera"]),
                   world=_world_from(d["world"]), senses=senses, seed=d["seed"])


def _world_dict(world: WorldSettings) -> dict:
    return dataclasses.asdict(world)


def _world_from(d: dict) -> WorldSettings:
    """`WorldSettings` from `_world_dict`'s data, its tuples restored (JSON has lists)."""
    t = d["ceiling_texture"]
    texture = Texture(t["kind"], tuple(tuple(c) for c in t["colors"]), t["scale"], t["seed"])
    return WorldSettings(**{**d, "ceiling_texture": texture, "light_direction": tuple(d["light_direction"])})


class SimBody:
    """One robot in one pybullet world. `reset` restores the whole world (movable objects too)."""

    def __init__(self, scene: Scene, settings: SimBodySettings = SimBodySettings(),
                 render_cache: RenderCache | None = None) -> None:
        self.settings = settings
        self.motor = settings.motor
        record = sim_motor(settings.motor)
        self._discrete = record.mode == DISCRETE_MODE
        self.world = World(scene, settings.world, render_cache)
        robot = settings.robot_settings()
        self.robot = record.robot(self.world, robot, settings.seed)
        self._initial = self.world.save_state()
        self._truth = Truth(0.0, 0.0, 0.0)
        self._resets = 0
        actuation = settings.senses.actuation
        self._senses = RobotSenses(settings.senses, robot.wheelbase, 1.0 / self.control_hz, settings.seed)
        self._executed = DiscreteActuation(actuation)  # the discrete robot's executed steps
        self._exact_steps = actuation.locobot_multiplier == 0.0 and actuation.sliding
        self._delay = CommandDelay(actuation)  # the velocity robot's late commands

    @property
    def control_hz(self) -> float:
        """[Hz] the body's steps a second (the world's control rate)."""
        return self.world.settings.control_hz

    def reset(self, x: float, y: float, yaw: float, episode: str = "", trial: int = 1) -> None:
        """The robot at (x, y, yaw), the world as at the start, the senses reset for `episode`'s
        trial `trial` (their random streams: `simhost.senses.streams`)."""
        self.world.restore_state(self._initial)
        # Fresh noise draws each trial (noise is what makes trials differ), reproducible per run.
        self.robot.reset(x, y, yaw, seed=self.settings.seed + self._resets)
        self._resets += 1
        self._executed.reset(self.settings.seed, episode, trial)
        self._delay.reset()
        self._truth = Truth(*self.robot.pose())
        self._senses.reset(self._truth, self._render(), episode, trial)

    def step(self, command: Command | None) -> None:
        stopped = command is None or command.action == "stop"
        if self._discrete:
            motor = MotorCommand(action="stop" if stopped else command.action)  # type: ignore[union-attr]
        else:  # a stop is a zero command, and time passes in the delay's queue too
            motor = MotorCommand(*self._delay.apply(*((0.0, 0.0) if stopped else (command.linear, command.angular))))  # type: ignore[union-attr]
        if self._discrete and not self._exact_steps:
            state = self.robot.execute(motor.action or "stop", self._executed, self.settings.senses.actuation.sliding)
        else:
            self.robot.apply(motor)
            state = self.robot.step()
        c = state.collision
        self._truth = Truth(*self.robot.pose(), collision=Collision(hit=c.hit, direction=c.direction, force=c.force))
        # the discrete robot's odometry reads the step its motors executed (translation, then turn)
        self._senses.step(self._truth, self._render(), self.robot.drove if self._discrete else None)

    def sense(self) -> Capture:
        """What the robot measures now: the frame's content (module doc)."""
        return self._senses.latest

    @property
    def declared_senses(self) -> DeclaredSenses:
        """What this body declares it senses (`EpisodeStart.senses`), in a robot adapter's words."""
        return self._senses.declared

    def truth(self) -> Truth:
        """The world as it is now: the true pose and the true contact of the last step."""
        return self._truth

    def _render(self) -> np.ndarray:
        camera = self.settings.camera
        return self.robot.render(camera.width, camera.height, camera.fov_deg) if camera.enabled else _BLIND

    def close(self) -> None:
        self.world.close()

    def __enter__(self) -> "SimBody":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
