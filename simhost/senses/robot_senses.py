"""What one robot measures over a trial, from what the world is (docs/senses.md): the truth (pose and
contact) and this tick's render in, the `Capture` the frame carries out. Pure: the bodies
(`simhost.world.sim_body`, `simhost.world.kinematic`) call it once at a trial's reset and once per
step, after the world has moved; the trial scores from the truth, the controller gets the capture.

With every sense `ideal` the capture is the truth and the render unchanged (bit for bit), as every
body gave before senses existed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from protocol.capture import Capture
from protocol.declared_senses import DeclaredSenses
from protocol.messages import Collision
from simhost.senses.bumpers import sensed_collision
from simhost.senses.camera import CameraSense
from simhost.senses.declared import declared_senses
from simhost.senses.odometry import Odometry, PlanarPose
from simhost.senses.settings import SenseSettings


@dataclass(frozen=True)
class Truth:
    """The world as it is at one tick: what the experimenter scores, not what the robot measures."""

    x: float  # [m] world frame
    y: float  # [m]
    heading: float  # [rad] CCW from +x
    collision: Collision = field(default_factory=lambda: Collision(hit=False))  # the true contact of the step that led here

    @property
    def pose(self) -> PlanarPose:
        return (self.x, self.y, self.heading)

    @classmethod
    def of(cls, capture: Capture) -> Truth:
        """The truth of a body whose measurement is exact (a test's scripted body, an ideal one)."""
        return cls(capture.x, capture.y, capture.heading, capture.collision)


class RobotSenses:
    """The odometry, bumpers and camera of one robot (module doc). `wheelbase` [m]: the robot's
    wheel separation (what odometry's E_d and E_b act through); `dt` [s]: one control period (the
    gyro's drift per step); `seed`: the run's seed (the senses' streams, `simhost.senses.streams`)."""

    def __init__(self, settings: SenseSettings, wheelbase: float, dt: float, seed: int) -> None:
        self.settings = settings
        self.dt, self.seed = dt, seed
        self.odometry = Odometry(settings.odometry, wheelbase)
        self.camera = CameraSense(settings.camera)
        self._truth: Truth | None = None
        self._latest: Capture | None = None

    @property
    def latest(self) -> Capture:
        """The last capture (a body's `sense()`): what the robot measures now."""
        if self._latest is None:
            raise RuntimeError("sense: reset() the body first")
        return self._latest

    @property
    def declared(self) -> DeclaredSenses:
        """What a body with these senses declares (`EpisodeStart.senses`), in a robot adapter's words."""
        return declared_senses(self.settings)

    def reset(self, truth: Truth, render: np.ndarray, episode: str, trial: int) -> Capture:
        """A trial starts with the robot at the episode's start (odometry reset there); its first capture."""
        self.odometry.reset(truth.pose, self.seed, episode, trial)
        self.camera.reset(self.seed, episode, trial)
        self._truth = truth
        return self._capture(truth, self.odometry.pose, render)

    def step(self, truth: Truth, render: np.ndarray, drove: float | None = None) -> Capture:
        """The capture after one step that took the robot from the last truth to `truth`. `drove`
        [rad]: the direction of the translation the motors executed, relative to the heading before
        the step, when a step translates and then turns (the discrete robot); the odometry reads the
        travel along it (`Odometry.step`)."""
        if self._truth is None:
            raise RuntimeError("RobotSenses.step: reset() first")
        pose = self.odometry.step(self._truth.pose, truth.pose, self.dt, drove)
        self._truth = truth
        return self._capture(truth, pose, render)

    def _capture(self, truth: Truth, pose: PlanarPose, render: np.ndarray) -> Capture:
        collision = sensed_collision(self.settings.bumpers, truth.collision, truth.heading, pose[2])
        out = self.camera.capture(render)
        self._latest = Capture(image=out.image, x=pose[0], y=pose[1], heading=pose[2], collision=collision,
                               dropped=out.dropped)
        return self._latest
