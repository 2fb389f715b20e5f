"""Imperfect motors (docs/senses.md, "Actuation"): what the robot does for what it is told.

- The discrete robot: each action executed through PyRobot's LoCoBot noise model
  (`simhost.senses.locobot_noise`, its multiplier `locobot_multiplier`, 0 = exact steps), and
  `sliding`: whether a blocked move slides along the obstacle (Habitat's default, and this
  project's before senses) or stops at the contact, as a robot whose bump sensors stop it does
  (the Habitat Challenge 2020 turned sliding off). The body reads `sliding`; this module has no
  geometry.
- The velocity robot: a command latency of `command_latency` control periods: the command applied
  in period n is the one given in period n − k (a robot's queue and bus); before the first one
  arrives the robot stands (zero speeds). Its motor perturbation (σ and b of each channel,
  docs/model.md §6) is the robot's own setting (`simhost.world.velocity_robot.VelocitySettings`),
  the paper's sweep axis, and stays there.

Random draws come from the trial's stream (`simhost.senses.streams`), a fixed number per step
whatever the settings.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, fields

from protocol.motors import DISCRETE_MODE, motor_kind
from simhost.senses.locobot_noise import ExecutedStep, noisy_step
from simhost.senses.streams import trial_stream

SENSE = "actuation"  # the streams' name
DISCRETE_FIELDS = ("locobot_multiplier", "sliding")
VELOCITY_FIELDS = ("command_latency",)


@dataclass(frozen=True)
class ActuationSettings:
    """What the motors get wrong (module doc). Every default is the `ideal` sense, today's robots."""

    locobot_multiplier: float = 0.0  # [-] discrete robot: LoCoBot noise × this (0: exact steps)
    sliding: bool = True  # discrete robot: a blocked move slides along the obstacle (False: stops at the contact)
    command_latency: int = 0  # [periods] velocity robot: a command is applied this many periods late

    def __post_init__(self) -> None:
        if not isinstance(self.sliding, bool):
            raise ValueError(f"actuation.sliding: expected true or false, got {self.sliding!r}")
        c = self.command_latency
        if isinstance(c, bool) or not isinstance(c, int) or c < 0:
            raise ValueError(f"actuation.command_latency: expected a whole number ≥ 0, got {c!r}")
        v = self.locobot_multiplier
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
            raise ValueError(f"actuation.locobot_multiplier: expected a finite number ≥ 0, got {v!r}")

    def check_motor(self, motor: str) -> None:
        """ValueError when a setting of the other motor kind is not its ideal value (it would be ignored)."""
        other = VELOCITY_FIELDS if motor_kind(motor).mode == DISCRETE_MODE else DISCRETE_FIELDS
        ideal = ActuationSettings()
        changed = [f.name for f in fields(self) if f.name in other and getattr(self, f.name) != getattr(ideal, f.name)]
        if changed:
            raise ValueError(f"actuation.{changed[0]}: applies to the other robot, not the {motor} one")


class DiscreteActuation:
    """The discrete robot's executed steps over one trial."""

    def __init__(self, settings: ActuationSettings) -> None:
        self.settings = settings
        self._rng = trial_stream(0, 0, 1, SENSE)

    def reset(self, seed: int, episode: int | str, trial: int) -> None:
        self._rng = trial_stream(seed, episode, trial, SENSE)

    def step(self, forward: float, turn: float) -> ExecutedStep:
        """What the robot executes when told to move `forward` [m] or `turn` [rad]."""
        return noisy_step(forward, turn, self.settings.locobot_multiplier, self._rng)


class CommandDelay:
    """The velocity robot's applied commands over one trial: each `command_latency` periods late."""

    def __init__(self, settings: ActuationSettings) -> None:
        self.settings = settings
        self._queue: deque[tuple[float, float]] = deque()
        self.reset()

    def reset(self) -> None:
        """A trial starts with nothing in the queue: zero speeds until the first command arrives."""
        self._queue = deque([(0.0, 0.0)] * self.settings.command_latency)

    def apply(self, linear: float, angular: float) -> tuple[float, float]:
        """The (linear, angular) the motors get this period, for the command given this period."""
        self._queue.append((linear, angular))
        return self._queue.popleft()
