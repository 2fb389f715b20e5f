"""Odometry: the pose a robot reports, integrated from what its wheels (and gyro) measured.

`pose = "truth"` (the `ideal` sense) reports the simulator's pose unchanged, a perfect GPS and
compass, as every body did before senses existed. `pose = "dead_reckoning"` integrates, frame by
frame, the true motion as a differential-drive robot's encoders see it (docs/senses.md, "Odometry"):

- the wheels measure the travel along the direction the motors drove (the heading, as the
  velocity robot turns; the executed step's direction on the discrete robot, which translates and
  then turns) and the turn; what an obstacle adds across it (a slide along a wall) moves no wheel
  and is not seen;
- systematic errors after UMBmark (Borenstein & Feng 1996): `e_d` = D_R / D_L, the effective
  wheel diameters' ratio at the nominal mean diameter (a straight run reads as a curve); `e_b` =
  b_actual / b_nominal (the wheels read every turn × E_b); and `scale`, the reported / true travel
  of both wheels (the mean diameter's error: every distance and turn read × scale);
- random errors per frame: `distance_noise`, σ of each step's travel relative to it, and
  `heading_noise_deg`, σ of each step's heading increment;
- the heading from the wheels' difference (`wheels`) or from a gyro (`gyro`), which measures the
  true turn plus a bias of `gyro_drift_deg_min`, its sign unknown (drawn per episode).

Systematic values are drawn per episode (mean ± its `_sd`, from the episode's stream), random ones
per frame (from the trial's), `simhost.senses.streams`. Each trial starts at the episode's start
pose: the robot is carried back and its odometry reset.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from protocol.angles import wrap_angle
from simhost.senses.streams import episode_stream, trial_stream

POSE_SOURCES = ("truth", "dead_reckoning")
HEADING_SOURCES = ("wheels", "gyro")
SENSE = "odometry"  # the streams' name

PlanarPose = tuple[float, float, float]  # x [m], y [m], heading [rad] (CCW from +x), world frame


@dataclass(frozen=True)
class OdometrySettings:
    """What the robot's odometry gets wrong (module doc). Every default is the `ideal` sense."""

    pose: str = "truth"  # "truth" | "dead_reckoning"
    heading: str = "wheels"  # dead reckoning's heading: "wheels" | "gyro"
    scale: float = 1.0  # [-] reported / true travel of both wheels (systematic, per episode)
    scale_sd: float = 0.0  # [-] spread of `scale` between episodes
    e_d: float = 1.0  # [-] UMBmark E_d = D_R / D_L (systematic)
    e_d_sd: float = 0.0  # [-]
    e_b: float = 1.0  # [-] UMBmark E_b = b_actual / b_nominal (systematic; the wheels read turns × E_b)
    e_b_sd: float = 0.0  # [-]
    distance_noise: float = 0.0  # [-] σ of each step's travel error, relative to the step (random)
    heading_noise_deg: float = 0.0  # [deg] σ of each step's heading-increment error (random)
    gyro_drift_deg_min: float = 0.0  # [deg/min] the gyro's bias; its sign drawn per episode

    def __post_init__(self) -> None:
        if self.pose not in POSE_SOURCES:
            raise ValueError(f"odometry.pose: expected one of {POSE_SOURCES}, got {self.pose!r}")
        if self.heading not in HEADING_SOURCES:
            raise ValueError(f"odometry.heading: expected one of {HEADING_SOURCES}, got {self.heading!r}")
        for name in ("scale", "e_d", "e_b"):
            _check_number(name, getattr(self, name), positive=True)
        for name in ("scale_sd", "e_d_sd", "e_b_sd", "distance_noise", "heading_noise_deg", "gyro_drift_deg_min"):
            _check_number(name, getattr(self, name), positive=False)


def _check_number(name: str, value: object, positive: bool) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"odometry.{name}: expected a finite number, got {value!r}")
    if (positive and value <= 0) or (not positive and value < 0):
        raise ValueError(f"odometry.{name}: expected {'> 0' if positive else '≥ 0'}, got {value!r}")


@dataclass(frozen=True)
class OdometryErrors:
    """One episode's systematic errors, as drawn."""

    scale: float
    e_d: float
    e_b: float
    gyro_bias: float  # [rad/s] signed


def draw_errors(settings: OdometrySettings, seed: int, episode: int | str) -> OdometryErrors:
    """The episode's systematic errors. Every draw is made whatever the settings, so one
    setting's value never shifts another's draws."""
    rng = episode_stream(seed, episode, SENSE)
    z_scale, z_d, z_b = (float(z) for z in rng.standard_normal(3))
    sign = 1.0 if rng.random() < 0.5 else -1.0
    s = settings
    factors = {"scale": s.scale + s.scale_sd * z_scale, "e_d": s.e_d + s.e_d_sd * z_d, "e_b": s.e_b + s.e_b_sd * z_b}
    for name, value in factors.items():
        if value <= 0:
            raise ValueError(f"odometry.{name}: the episode's draw is {value:.4g} (≤ 0); its spread is too wide")
    return OdometryErrors(gyro_bias=sign * math.radians(s.gyro_drift_deg_min) / 60.0, **factors)


class Odometry:
    """The reported pose of one robot over one trial (module doc). Pure: true poses in, reported out.

    `wheelbase` [m] is the robot's actual wheel separation (what E_d and E_b act through).
    """

    def __init__(self, settings: OdometrySettings, wheelbase: float) -> None:
        if not (math.isfinite(wheelbase) and wheelbase > 0):
            raise ValueError(f"odometry: expected a wheelbase > 0 [m], got {wheelbase!r}")
        self.settings = settings
        self.wheelbase = wheelbase
        self.errors = OdometryErrors(1.0, 1.0, 1.0, 0.0)
        self._pose: PlanarPose = (0.0, 0.0, 0.0)
        self._rng = trial_stream(0, 0, 1, SENSE)

    def reset(self, start: PlanarPose, seed: int, episode: int | str, trial: int) -> PlanarPose:
        """Start a trial at the episode's start pose (the robot carried back); returns the reported pose."""
        self.errors = draw_errors(self.settings, seed, episode)
        self._rng = trial_stream(seed, episode, trial, SENSE)
        self._pose = start
        return start

    @property
    def pose(self) -> PlanarPose:
        return self._pose

    def step(self, before: PlanarPose, after: PlanarPose, dt: float, drove: float | None = None) -> PlanarPose:
        """The reported pose after the robot truly moved from `before` to `after` in `dt` [s].

        `drove` [rad]: the direction the motors translated the robot, relative to its heading at
        the start of the step, when a step translates first and then turns (the discrete robot's
        executed step, `simhost.senses.locobot_noise`); the wheels see the travel along it. None:
        the robot drives along its heading as it turns (the velocity robot), and the wheels see the
        travel along the step's mean heading. Either way what an obstacle adds across it (a slide
        along a wall) moves no wheel and is not seen."""
        if self.settings.pose == "truth":
            self._pose = after
            return after
        turn = wrap_angle(after[2] - before[2])
        if drove is None:
            forward, _ = wheel_motion(before, after)
            offset = turn / 2
        else:
            direction = before[2] + drove
            forward = (after[0] - before[0]) * math.cos(direction) + (after[1] - before[1]) * math.sin(direction)
            offset = drove
        travel, reported_turn = self._measured(forward, turn, dt)
        x, y, heading = self._pose
        along = heading + (reported_turn / 2 if drove is None else offset)
        self._pose = (x + travel * math.cos(along), y + travel * math.sin(along), wrap_angle(heading + reported_turn))
        return self._pose

    def _measured(self, forward: float, turn: float, dt: float) -> tuple[float, float]:
        """(travel [m], turn [rad]) as the encoders and the gyro read one step's true motion."""
        s, e, b = self.settings, self.errors, self.wheelbase
        z_distance, z_heading = (float(z) for z in self._rng.standard_normal(2))
        right, left = forward + turn * b / 2, forward - turn * b / 2  # each wheel's true travel
        right *= e.scale * (e.e_d + 1) / (2 * e.e_d)  # read with the nominal diameter: a bigger wheel reads short
        left *= e.scale * (e.e_d + 1) / 2
        travel = (right + left) / 2 * (1.0 + s.distance_noise * z_distance)
        if s.heading == "gyro":
            reported_turn = turn + e.gyro_bias * dt
        else:
            reported_turn = (right - left) * e.e_b / b  # nominal wheelbase b / E_b
        return travel, reported_turn + math.radians(s.heading_noise_deg) * z_heading


def wheel_motion(before: PlanarPose, after: PlanarPose) -> tuple[float, float]:
    """(travel along the mean heading [m], turn [rad]) of a true step: what wheels can see of it;
    the sideways part of the displacement moves no wheel."""
    turn = wrap_angle(after[2] - before[2])
    mid = before[2] + turn / 2
    forward = (after[0] - before[0]) * math.cos(mid) + (after[1] - before[1]) * math.sin(mid)
    return forward, turn
