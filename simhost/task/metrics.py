"""Task metrics (docs/model.md §8): success, SPL, path length, collisions.

Success has two rules, one per simulator the paper used:

| rule            | simulator      | a trial succeeds when ...                                 |
|-----------------|----------------|-----------------------------------------------------------|
| "stop_within"   | Habitat        | the controller says `stop` with the robot centre within   |
|                 | (discrete)     | `radius` of the goal. A stop farther away ends the trial  |
|                 |                | as a failure (outcome "aborted", reason says how far).    |
| "centre_within" | iGibson        | the robot centre is within `radius` of the goal at any    |
|                 | (velocity)     | frame; the trial ends there. `stop` is ignored.           |
| "end_within"    | the authors'   | the trial ends when the centre is within `stop_radius`    |
|                 | iGibson runs   | (the robot's radius, 0.084 m) and succeeds when the final |
|                 | (V11)          | position, at that end or the last frame, is within        |
|                 |                | `radius` (0.2 m). `stop` is ignored.                      |

Either way a trial that reaches `max_frames` without success ends as "timeout".

SPL = S · l / max(p, l) (Anderson et al. 2018): S success (0/1), l the geodesic (shortest
feasible) length start → goal, p the length travelled. Collisions: by default the number of
collision *events* (a frame with contact after a frame without), so one long scrape along a
wall is one collision; "frames" counts every frame in contact (Habitat's per-step count).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from controller.profiles import base_profile
from simhost.world.polyline import path_length  # the p of SPL (docs/model.md)

SuccessRule = Literal["stop_within", "centre_within", "end_within"]
Outcome = Literal["success", "timeout", "aborted"]
CollisionCounting = Literal["events", "frames"]

SUCCESS_RULES: tuple[str, ...] = ("stop_within", "centre_within", "end_within")
VELOCITY_STOP_RADIUS = 0.084  # [m] V11: the authors' velocity trials end inside the robot's radius
OUTCOMES: tuple[str, ...] = ("success", "timeout", "aborted")
SUCCESS_RADIUS = 0.2  # [m] paper and Habitat default
MAX_FRAMES = 500  # frames per trial (docs/model.md)


def success_rule_for(robot: str, profile: str = "published") -> tuple[SuccessRule, float | None]:
    """(success rule, stop radius [m] or None) of a robot's trials (module table): Habitat's stop
    for the discrete robot; for the velocity robot the authors' iGibson end (V11: stop inside the
    robot's radius, score the final position) under the profiles that follow the published code,
    "centre_within" under the paper's (`controller.profiles.base_profile`)."""
    if robot == "discrete":
        return "stop_within", None
    if robot != "velocity":
        raise ValueError(f"robot: expected 'discrete' or 'velocity', got {robot!r}")
    if base_profile(profile) == "published":
        return "end_within", VELOCITY_STOP_RADIUS
    return "centre_within", None


def spl(success: bool, geodesic_length: float, path_length: float) -> float:
    """Success weighted by path length, S · l / max(p, l), in [0, 1].

    geodesic_length l [m] > 0; path_length p [m] ≥ 0. p < l (possible when the success disk
    is entered before the goal itself, or from grid error in l) gives 1, not more.
    """
    if not (math.isfinite(geodesic_length) and geodesic_length > 0):
        raise ValueError(f"geodesic_length: expected > 0 m, got {geodesic_length!r}")
    if not (math.isfinite(path_length) and path_length >= 0):
        raise ValueError(f"path_length: expected ≥ 0 m, got {path_length!r}")
    if not success:
        return 0.0
    return geodesic_length / max(path_length, geodesic_length)


def is_success(
    rule: SuccessRule,
    position_xy: Sequence[float],
    goal_xy: Sequence[float],
    radius: float = SUCCESS_RADIUS,
    stopped: bool = False,
) -> bool:
    """Whether this frame counts as success under `rule` (see the module table).

    position_xy, goal_xy [m] world frame; radius [m]; stopped: the controller said stop.
    """
    if rule not in SUCCESS_RULES:
        raise ValueError(f"rule: expected one of {SUCCESS_RULES}, got {rule!r}")
    within = math.dist(position_xy[:2], goal_xy[:2]) <= radius
    return within and stopped if rule == "stop_within" else within


def count_collisions(hits: Sequence[bool], counting: CollisionCounting = "events") -> int:
    """Collisions in a trial from the per-frame contact flags.

    "events": rising edges (contact after no contact, or in the first frame); "frames": every
    frame in contact.
    """
    h = np.asarray(hits, dtype=bool)
    if counting == "frames":
        return int(h.sum())
    if counting == "events":
        if h.size == 0:
            return 0
        return int(h[0]) + int(np.sum(h[1:] & ~h[:-1]))
    raise ValueError(f"counting: expected 'events' or 'frames', got {counting!r}")


@dataclass(frozen=True)
class TrialResult:
    """The outcome of one trial of one episode."""

    episode_id: str
    trial: int  # 1-based trial number within the episode
    success: bool
    spl: float  # [0, 1]
    path_length: float  # [m] travelled
    geodesic_length: float  # [m] shortest feasible start → goal
    collisions: int
    frames: int  # frames the trial ran
    outcome: Outcome
    reason: str = ""  # human-readable why, e.g. "stopped 1.32 m from the goal"

    def __post_init__(self) -> None:
        if self.outcome not in OUTCOMES:
            raise ValueError(f"outcome: expected one of {OUTCOMES}, got {self.outcome!r}")
        if self.success != (self.outcome == "success"):
            raise ValueError(f"success: {self.success} contradicts outcome {self.outcome!r}")
        if not 0.0 <= self.spl <= 1.0:
            raise ValueError(f"spl: expected [0, 1], got {self.spl}")
        if not self.success and self.spl != 0.0:
            raise ValueError(f"spl: a failed trial scores 0, got {self.spl}")
        for name in ("trial", "collisions", "frames"):
            v = getattr(self, name)
            if not isinstance(v, int) or v < 0:
                raise ValueError(f"{name}: expected an int ≥ 0, got {v!r}")
        if not (math.isfinite(self.path_length) and self.path_length >= 0):
            raise ValueError(f"path_length: expected ≥ 0 m, got {self.path_length}")
        if not (math.isfinite(self.geodesic_length) and self.geodesic_length > 0):
            raise ValueError(f"geodesic_length: expected > 0 m, got {self.geodesic_length}")


class TrialMonitor:
    """Follows one trial frame by frame and decides when and how it ends.

    Call `step()` once per frame with the robot's position after that frame's motion; it
    returns the outcome when the trial ends (then stops accepting frames), else None.
    `abort(reason)` ends it from outside (a peer died, a bad message). `result()` gives the
    `TrialResult`.
    """

    def __init__(
        self,
        episode_id: str,
        trial: int,
        start_xy: Sequence[float],
        goal_xy: Sequence[float],
        geodesic_length: float,
        rule: SuccessRule,
        max_frames: int = MAX_FRAMES,
        radius: float = SUCCESS_RADIUS,
        collision_counting: CollisionCounting = "events",
    ):
        if rule not in SUCCESS_RULES or rule == "end_within":  # end_within needs its stop radius: trial.py
            raise ValueError(f"rule: expected 'stop_within' or 'centre_within', got {rule!r}")
        if max_frames < 1:
            raise ValueError(f"max_frames: expected ≥ 1, got {max_frames}")
        if not radius > 0:
            raise ValueError(f"radius: expected > 0 m, got {radius}")
        if collision_counting not in ("events", "frames"):
            raise ValueError(f"collision_counting: expected 'events' or 'frames', "
                             f"got {collision_counting!r}")
        spl(False, geodesic_length, 0.0)  # validates geodesic_length
        self.episode_id, self.trial = episode_id, trial
        self.goal = (float(goal_xy[0]), float(goal_xy[1]))
        self.geodesic_length = float(geodesic_length)
        self.rule, self.max_frames, self.radius = rule, max_frames, radius
        self.collision_counting = collision_counting
        self._position = (float(start_xy[0]), float(start_xy[1]))
        self.frames = 0
        self.path_length = 0.0  # [m]
        self.collisions = 0
        self._was_hit = False
        self.outcome: Outcome | None = None
        self.reason = ""

    @property
    def done(self) -> bool:
        return self.outcome is not None

    def step(
        self, position_xy: Sequence[float], collided: bool = False, stopped: bool = False
    ) -> Outcome | None:
        """Account one frame: position_xy [m] after it, whether it had contact, whether the
        controller said stop. Returns the outcome if the trial ended on this frame."""
        if self.done:
            raise ValueError(f"trial {self.episode_id}#{self.trial} already ended ({self.outcome})")
        p = (float(position_xy[0]), float(position_xy[1]))
        self.frames += 1
        self.path_length += math.dist(self._position, p)
        self._position = p
        if collided and (self.collision_counting == "frames" or not self._was_hit):
            self.collisions += 1
        self._was_hit = bool(collided)
        distance = math.dist(p, self.goal)
        if is_success(self.rule, p, self.goal, self.radius, stopped):
            self._end("success", f"within {distance:.3f} m of the goal at frame {self.frames}")
        elif self.rule == "stop_within" and stopped:
            self._end("aborted", f"stopped {distance:.3f} m from the goal "
                                 f"(radius {self.radius} m) at frame {self.frames}")
        elif self.frames >= self.max_frames:
            self._end("timeout", f"{self.frames} frames, {distance:.3f} m from the goal")
        return self.outcome

    def abort(self, reason: str) -> None:
        """End the trial from outside (e.g. the controller vanished)."""
        if not self.done:
            self._end("aborted", reason)

    def _end(self, outcome: Outcome, reason: str) -> None:
        self.outcome, self.reason = outcome, reason

    def result(self) -> TrialResult:
        if not self.done:
            raise ValueError(f"trial {self.episode_id}#{self.trial} has not ended yet")
        success = self.outcome == "success"
        return TrialResult(
            episode_id=self.episode_id,
            trial=self.trial,
            success=success,
            spl=spl(success, self.geodesic_length, self.path_length),
            path_length=self.path_length,
            geodesic_length=self.geodesic_length,
            collisions=self.collisions,
            frames=self.frames,
            outcome=self.outcome,  # type: ignore[arg-type]
            reason=self.reason,
        )


# ---- aggregation --------------------------------------------------------------------------


def _nonempty(results: Sequence[TrialResult]) -> Sequence[TrialResult]:
    if len(results) == 0:
        raise ValueError("results: expected at least one trial result")
    return results


def success_rate(results: Sequence[TrialResult]) -> float:
    """SR: fraction of successful trials, [0, 1]."""
    return float(np.mean([r.success for r in _nonempty(results)]))


def mean_spl(results: Sequence[TrialResult]) -> float:
    """Mean SPL over trials (failures count as 0), [0, 1]."""
    return float(np.mean([r.spl for r in _nonempty(results)]))


def mean_collisions(results: Sequence[TrialResult]) -> float:
    """Mean number of collisions per trial."""
    return float(np.mean([r.collisions for r in _nonempty(results)]))


@dataclass(frozen=True)
class Summary:
    """Aggregate figures over a set of trial results."""

    n: int  # number of trials
    success_rate: float  # [0, 1]
    spl: float  # mean SPL, [0, 1]
    collisions: float  # mean collisions per trial
    path_length: float  # [m] mean path travelled


def summarize(results: Sequence[TrialResult]) -> Summary:
    """SR, mean SPL, mean collisions and mean path length over `results`."""
    _nonempty(results)
    return Summary(
        n=len(results),
        success_rate=success_rate(results),
        spl=mean_spl(results),
        collisions=mean_collisions(results),
        path_length=float(np.mean([r.path_length for r in results])),
    )
