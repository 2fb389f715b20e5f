"""A pybullet robot in a scene as a protocol body (`simhost.task.trial.Body`): maps wire commands to
motor commands, and camera + odometry + collision to what a frame carries."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from protocol.capture import Capture
from protocol.messages import Collision, Command
from simhost.world.robots import (COLLISION_SENSORS, VELOCITY_PROFILES, DiscreteRobot, DiscreteSettings, MotorCommand,
                                  VelocityRobot, VelocitySettings, velocity_profile)
from simhost.world.scene_model import Scene
from simhost.world.engine import World, WorldSettings
from simhost.world.render_cache import RenderCache


_BLIND = np.zeros((1, 1, 3), np.uint8)  # the frame of a body without a camera (read-only)
_BLIND.flags.writeable = False


@dataclass(frozen=True)
class SimBodySettings:
    motor: str = "discrete"  # "discrete" (Habitat-like) | "velocity" (iGibson-Freight-like)
    width: int = 64  # [px] camera
    height: int = 64  # [px]
    fov_deg: float = 90.0
    camera: bool = True  # False: frames carry a 1×1 black image, nothing is rendered (for agents
    # that never look, A1 and A2: their runs then cost no rendering)
    sigma_omega: float = 0.0  # velocity robot: σ_ω of the angular motor noise (docs/model.md §6 "Motor perturbation", V10)
    bias_omega: float = 0.0  # velocity robot: b_ω, our sign (positive = counter-clockwise)
    sigma_v: float = 0.0  # velocity robot: σ_v of the linear motor noise (V10)
    bias_v: float = 0.0  # velocity robot: b_v
    seed: int = 0  # motor noise
    velocity_profile: str = "published"  # velocity robot: "published" (the authors' Freight) | "scaled" (robots.velocity_profile)
    collision_sensor: str | None = None  # velocity robot: "last_substep" | "substep_mean"; None: the profile's
    world: WorldSettings = field(default_factory=WorldSettings)

    def __post_init__(self) -> None:
        if self.motor not in ("discrete", "velocity"):
            raise ValueError(f"motor: expected 'discrete' or 'velocity', got {self.motor!r}")
        if self.velocity_profile not in VELOCITY_PROFILES:
            raise ValueError(f"velocity_profile: expected one of {VELOCITY_PROFILES}, got {self.velocity_profile!r}")
        if self.collision_sensor is not None and self.collision_sensor not in COLLISION_SENSORS:
            raise ValueError(f"collision_sensor: expected one of {COLLISION_SENSORS} or None, got {self.collision_sensor!r}")
        self.velocity_settings()  # checks the motor perturbation numbers

    def velocity_settings(self) -> VelocitySettings:
        """The velocity robot's settings: the profile with this body's perturbation and sensor."""
        sensor = {} if self.collision_sensor is None else {"collision_sensor": self.collision_sensor}
        return velocity_profile(self.velocity_profile, sigma_omega=self.sigma_omega, bias_omega=self.bias_omega,
                                sigma_v=self.sigma_v, bias_v=self.bias_v, **sensor)


class SimBody:
    """One robot in one pybullet world. `reset` restores the whole world (movable objects too)."""

    def __init__(self, scene: Scene, settings: SimBodySettings = SimBodySettings(),
                 render_cache: RenderCache | None = None) -> None:
        self.settings = settings
        self.motor = settings.motor
        self.world = World(scene, settings.world, render_cache)
        if settings.motor == "discrete":
            self.robot: DiscreteRobot | VelocityRobot = DiscreteRobot(self.world, DiscreteSettings())
        else:
            self.robot = VelocityRobot(self.world, settings.velocity_settings(), seed=settings.seed)
        self._initial = self.world.save_state()
        self._collision = Collision(hit=False)
        self._resets = 0

    def reset(self, x: float, y: float, yaw: float) -> None:
        self.world.restore_state(self._initial)
        if isinstance(self.robot, VelocityRobot):
            # Fresh noise draws each trial (noise is what makes trials differ), reproducible per run.
            self.robot.reset(x, y, yaw, seed=self.settings.seed + self._resets)
        else:
            self.robot.reset(x, y, yaw)
        self._collision = Collision(hit=False)
        self._resets += 1

    def step(self, command: Command | None) -> None:
        if command is None or command.action == "stop":
            motor = MotorCommand(action="stop") if self.motor == "discrete" else MotorCommand()
        elif self.motor == "discrete":
            motor = MotorCommand(action=command.action)
        else:
            motor = MotorCommand(linear=command.linear, angular=command.angular)
        self.robot.apply(motor)
        c = self.robot.step().collision
        self._collision = Collision(hit=c.hit, direction=c.direction, force=c.force)

    def sense(self) -> Capture:
        x, y, heading = self.robot.pose()
        if self.settings.camera:
            image = self.robot.render(self.settings.width, self.settings.height, self.settings.fov_deg)
        else:
            image = _BLIND
        return Capture(image=image, x=x, y=y, heading=heading, collision=self._collision)

    def close(self) -> None:
        self.world.close()

    def __enter__(self) -> "SimBody":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
