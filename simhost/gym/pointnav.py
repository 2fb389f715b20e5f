"""`mbcx/PointNav-v0`: point-goal navigation on the simulated robots, as a Gymnasium environment.

One Gymnasium episode is one trial of the task, stepped here (`simhost.task.trial.Trial`, the trial
`simhost run` drives, so success, the frame limit, SPL and collisions follow its rules exactly):
the robot starts at the episode's start pose and must reach the goal.

=============================  ===================================  ==========================================
observation                    space                                meaning
=============================  ===================================  ==========================================
``rgb``                        Box(uint8, (H, W, 3))                the front camera (256×256 by default, `SimBodySettings.camera`)
``pointgoal_with_gps_compass`` Box(float32, (2,), [0, -π]..[100, π]) (distance [m], angle [rad]) to the goal from
                                                                    the robot, the angle relative to the heading,
                                                                    counter-clockwise positive (Habitat's)
``collision``                  Box(float32, (2,), [0, -π]..[1, π])  (hit 0|1 in the last step, direction [rad] of
                                                                    the push received, relative to the heading;
                                                                    0 without a hit)
=============================  ===================================  ==========================================

Actions, by the motor kind's command mode (`protocol.motors`): discrete ``Discrete(4)`` in
Habitat's order, 0 stop, 1 forward (0.25 m), 2 left, 3 right (10°); velocity
``Box(-1, 1, (2,), float64)``: (v, ω) normalised forward speed and turn rate, CCW positive (float64
so that a controller's commands pass unchanged). The task scores it (``task=``, default the motor
kind's own, `simhost/task/tasks.py`): the discrete robot's ``habitat`` succeeds by stopping within
the success radius (a stop elsewhere ends the episode as a failure); the velocity robot's
``igibson_authors`` ends a trial inside the robot's radius and scores its final position (V11);
``igibson`` succeeds when the centre enters the success radius.

Reward: 1 on success, else 0 (a sparse reward; shaping is the caller's, e.g. from
``info["distance_to_goal"]``). ``terminated`` when the trial ends with outcome ``success`` or
``aborted`` (a stop outside the success radius); ``truncated`` when it reaches its frame limit (the
task's, 500, unless ``max_frames`` says otherwise) without success (outcome ``timeout``; under
``igibson_authors`` a last frame within the success radius is a success, so ``terminated``).

The observation is what the robot measures (the body's senses, ``SimBodySettings.senses``,
docs/senses.md): with ``typical`` senses the goal vector comes from odometry that drifts and the
collision from bumper zones, as in Habitat's setting without GPS+compass. ``info`` keeps the truth
apart.

``info``: ``episode_id``, ``success``, ``spl`` (0 until the end; None without a geodesic length),
``collisions`` (frames in contact so far, the truth's), ``distance_to_goal`` [m] (Euclidean, true
centre to goal), ``path_length`` [m] (the truth's), ``frames``, ``true_pose`` (x, y, heading)
[m, m, rad] and ``true_collision_direction`` [rad, world frame] (the world as it is), and what a
controller working in the world frame needs, as the robot measures it: ``pose`` (x, y, heading)
[m, m, rad], ``goal`` (x, y) [m], ``success_radius`` [m] (the score's), ``stop_radius`` [m] (where
the trial ends and a controller should stop: the velocity robot's radius, 0.084 m, under
``igibson_authors`` (V11); else the success radius), ``task`` (its name), ``collision_direction``
[rad, world frame]. At the end also ``outcome`` and ``reason``.

``reset(seed=...)`` picks the episode with the environment's generator (the same seed, the same
episode); ``options={"episode_id": ...}`` or ``{"index": ...}`` picks one by name or position.
Episodes: the standard validation set of the robot (105, `simhost/data/val_<robot>.json`) or a
dataset file (``episodes=PATH``, Habitat's PointNav fields, `simhost.task.episodes`).
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from protocol.capture import Capture
from protocol.messages import CONTROL_HZ, Collision, Command, Frame
from protocol.motors import DISCRETE_MODE, VELOCITY_MODE
from simhost.world.motors import sim_motor
from simhost.task.datasets import standard_dataset
from simhost.task.episodes import Episode, read_dataset
from simhost.task.tasks import Task, task_named
from simhost.task.trial import Trial, TrialSpec
from simhost.world.scene_ids import load_scene
from simhost.world.sim_body import SimBody, SimBodySettings

MAX_DISTANCE = 100.0  # [m] the observation space's bound on the goal distance (a scene is a few rooms)
ACTIONS = ("stop", "forward", "left", "right")  # Habitat's order: STOP, MOVE_FORWARD, TURN_LEFT, TURN_RIGHT
ACTION_SPACES = {  # by command mode
    DISCRETE_MODE: lambda: spaces.Discrete(len(ACTIONS)),
    VELOCITY_MODE: lambda: spaces.Box(-1.0, 1.0, (2,), np.float64),
}


def relative_angle(angle: float, heading: float) -> float:
    """`angle` seen from `heading`, wrapped to [-π, π] [rad]."""
    return math.remainder(angle - heading, math.tau)


class PointNavEnv(gym.Env):
    """See the module docstring (observation, actions, reward, info)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": CONTROL_HZ}

    def __init__(self, motor: str = "discrete", episodes: str | Path | None = None, render_mode: str | None = None,
                 max_frames: int | None = None, body: SimBodySettings | None = None, task: str | Task | None = None,
                 robot: str | None = None) -> None:
        if robot is not None:  # the keyword's legacy name (one name per concept: motor)
            warnings.warn("PointNavEnv(robot=...) is deprecated: write motor=...", DeprecationWarning, stacklevel=2)
            motor = robot
        record = sim_motor(motor)  # ValueError naming the known kinds
        task = task if isinstance(task, Task) else task_named(task or record.task)
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: expected None or 'rgb_array', got {render_mode!r}")
        if max_frames is not None and not (isinstance(max_frames, int) and max_frames >= 1):
            raise ValueError(f"max_frames: expected an integer >= 1, got {max_frames!r}")
        self.task = task
        self.success_rule, self.stop_radius = task.success_rule, task.stop_radius
        self.motor, self.render_mode = motor, render_mode
        self.max_frames = max_frames if max_frames is not None else task.max_frames
        self.body_settings = body if body is not None else SimBodySettings(motor=motor)
        if self.body_settings.motor != motor:
            raise ValueError(f"body: settings for the {self.body_settings.motor} robot given for the {motor} one")
        if episodes is None and record.dataset is None:
            raise ValueError(f"episodes: the {motor} robot has no standard set; give an episode file")
        self.episodes: list[Episode] = read_dataset(episodes) if episodes is not None else standard_dataset(record.dataset)
        if not self.episodes:
            raise ValueError(f"episodes: none in {episodes}")
        h, w = self.body_settings.camera.height, self.body_settings.camera.width
        self.observation_space = spaces.Dict({
            "rgb": spaces.Box(0, 255, (h, w, 3), np.uint8),
            "pointgoal_with_gps_compass": spaces.Box(np.array([0.0, -math.pi], np.float32),
                                                     np.array([MAX_DISTANCE, math.pi], np.float32), dtype=np.float32),
            "collision": spaces.Box(np.array([0.0, -math.pi], np.float32), np.array([1.0, math.pi], np.float32),
                                    dtype=np.float32),
        })
        self._mode = record.mode
        self.action_space = ACTION_SPACES[record.mode]()
        self._body: SimBody | None = None
        self._scene_id: str | None = None
        self._episode: Episode | None = None
        self._trials: dict[str, int] = {}  # trials started per episode id
        self._next_seq = 0  # seqs keep increasing over the environment's trials, as in an episode of `simhost run`
        self._trial: Trial | None = None
        self._frame: Frame | None = None  # the frame the next action answers; None once the trial has ended
        self._last_obs: dict | None = None
        self._state: tuple[float, float, float, Collision] | None = None  # x, y, heading, collision observed

    # --- Gymnasium API -----------------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        episode = self._choose(options or {})
        if self._body is None or self._scene_id != episode.scene_id:
            if self._body is not None:
                self._body.close()
            self._body, self._scene_id = SimBody(load_scene(episode.scene_id), self.body_settings), episode.scene_id
        self._episode = episode
        trial = self._trials.get(episode.episode_id, 0) + 1
        self._trials[episode.episode_id] = trial
        spec = TrialSpec(episode_id=episode.episode_id, trial=trial, start=(*episode.start_xy, episode.start_yaw),
                         goal=episode.goal_xy, success_radius=episode.success_radius, max_frames=self.max_frames,
                         success_rule=self.success_rule, stop_radius=self.stop_radius,  # type: ignore[arg-type]
                         geodesic_length=episode.geodesic_length)
        self._trial = Trial(self._body, spec, first_seq=self._next_seq)
        self._went_on(self._trial.reset())  # None: it ended at once (started inside the radius)
        return self._fresh(), self._info()

    def step(self, action):
        trial, frame = self._trial, self._frame
        if trial is None or frame is None:
            raise RuntimeError("step: call reset() first (the episode has ended)")
        self._went_on(trial.step(self._command(frame.seq, action)))
        if self._frame is not None:
            return self._fresh(), 0.0, False, False, self._info()
        outcome = trial.record.outcome
        return self._fresh(), float(outcome == "success"), outcome in ("success", "aborted"), outcome == "timeout", \
            self._info()

    def render(self):
        if self.render_mode == "rgb_array" and self._last_obs is not None:
            return self._last_obs["rgb"].copy()
        return None

    def close(self) -> None:
        self._trial = self._frame = None
        if self._body is not None:
            self._body.close()
            self._body = None

    # --- the pieces ------------------------------------------------------------------------------------

    def _choose(self, options: dict) -> Episode:
        unknown = set(options) - {"episode_id", "index"}
        if unknown:
            raise ValueError(f"options: unknown {sorted(unknown)}; expected 'episode_id' or 'index'")
        if "episode_id" in options:
            chosen = [e for e in self.episodes if e.episode_id == options["episode_id"]]
            if not chosen:
                raise ValueError(f"options: episode_id {options['episode_id']!r} is none of the {len(self.episodes)} episodes")
            return chosen[0]
        if "index" in options:
            index = options["index"]
            if not (isinstance(index, (int, np.integer)) and 0 <= index < len(self.episodes)):
                raise ValueError(f"options: index expected in 0..{len(self.episodes) - 1}, got {index!r}")
            return self.episodes[int(index)]
        return self.episodes[int(self.np_random.integers(len(self.episodes)))]

    def _command(self, seq: int, action) -> Command:
        if self._mode == DISCRETE_MODE:
            if not self.action_space.contains(action):
                raise ValueError(f"action: expected 0..3 ({', '.join(ACTIONS)}), got {action!r}")
            return Command(seq=seq, mode=DISCRETE_MODE, action=ACTIONS[int(action)])  # type: ignore[arg-type]
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (2,) or not np.all(np.isfinite(a)):
            raise ValueError(f"action: expected (v, ω), two finite numbers in [-1, 1], got {action!r}")
        a = np.clip(a, -1.0, 1.0)
        return Command(seq=seq, mode=VELOCITY_MODE, linear=float(a[0]), angular=float(a[1]))

    def _fresh(self) -> dict:
        """A copy of the newest observation: what a caller keeps is never changed by a later call."""
        assert self._last_obs is not None
        return {key: value.copy() for key, value in self._last_obs.items()}

    def _went_on(self, frame: Frame | None) -> None:
        """The trial has moved on to `frame` (None: it has ended). Observe what the body sensed last:
        the frame's content, or at the end the final state (the last frame's after a stop, else the
        state after the last step)."""
        assert self._trial is not None
        self._frame = frame
        if frame is None:
            self._next_seq = self._trial.record.next_seq
        sample: Capture = self._trial.sample
        x, y, collision = float(sample.x), float(sample.y), sample.collision
        heading = math.remainder(sample.heading, math.tau)  # as the frame carries it
        gx, gy = self._episode.goal_xy  # type: ignore[union-attr]
        distance = min(math.hypot(gx - x, gy - y), MAX_DISTANCE)
        angle = relative_angle(math.atan2(gy - y, gx - x), heading)
        push = relative_angle(collision.direction, heading) if collision.hit else 0.0
        self._state = (x, y, heading, collision)
        self._last_obs = {"rgb": np.ascontiguousarray(sample.image, dtype=np.uint8),
                          "pointgoal_with_gps_compass": np.array([distance, angle], np.float32),
                          "collision": np.array([1.0 if collision.hit else 0.0, push], np.float32)}

    def _info(self) -> dict:
        e, trial = self._episode, self._trial
        assert e is not None and trial is not None and self._state is not None
        record = trial.record if trial.done else None
        x, y, heading, collision = self._state
        truth = trial.truth
        info = {
            "episode_id": e.episode_id,
            "success": bool(record is not None and record.outcome == "success"),
            "spl": record.spl if record is not None else (0.0 if e.geodesic_length else None),
            "collisions": trial.record.collisions,
            "distance_to_goal": math.hypot(e.goal_xy[0] - truth.x, e.goal_xy[1] - truth.y),
            "path_length": trial.record.path_length,
            "frames": trial.record.frames,
            "pose": (x, y, heading),
            "goal": tuple(e.goal_xy),
            "success_radius": e.success_radius,
            "stop_radius": self.stop_radius or e.success_radius,  # where a controller stops (V11: the robot's radius)
            "task": self.task.name,
            "collision_direction": collision.direction,
            "true_pose": (truth.x, truth.y, math.remainder(truth.heading, math.tau)),
            "true_collision_direction": truth.collision.direction,
        }
        if record is not None:
            info["outcome"], info["reason"] = record.outcome, record.reason
        return info
