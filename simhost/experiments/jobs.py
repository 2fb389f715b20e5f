"""The paper's evaluation as jobs (docs/model.md §5 "Memory across trials", §7 "Ablations", §8 "Task, metrics, robots").

A job is one episode (scene, start, goal, robot, motor noise) and the runs made on it; a run is
one variant of the controller (agent settings) for some trials. The benchmark's job has four
runs, the robustness sweep's two:

=======  ==============================================  ======  =============================
run      agent settings (`controller/settings.py`)        trials  ends early
=======  ==============================================  ======  =============================
``A1``   variant A1 (odometry only)                       1       -
``A2``   variant A2 (odometry + escape, no MB)            1       -
``full`` variant full, consolidating as its profile says  ≤ 20    when learning finished
``OL``   variant full, consolidation "unconditional"      20      never
=======  ==============================================  ======  =============================

The full run's consolidation is its profile's rule (`bench_runs`): selective (eq. 6) in the
``paper`` profile, weight snapshots (rule 10) in ``published`` on the discrete robot; where the rule
is itself unconditional (``published`` on the velocity robot, V1) there is no separate full run and
everything is read off the OL run.

"first", "learnt" and "CP" are read off these runs by `summary.py`: first = trial 1 of
``full``; learnt = the trial of ``full`` before SPL first drops
(`simhost.task.episode_runner.learnt_index`);
CP = the best-SPL trial of ``OL``. Why CP comes from OL: the paper's CP keeps every trial's
weights of the run *without* selective consolidation and reports the best checkpoint. In
lockstep the simulation is deterministic, so evaluating the checkpoint saved after trial k−1
would replay trial k of the OL run exactly (same start weights, same world, same learning
during the trial); the OL trials *are* the checkpoint evaluations, and CP is their best SPL
(ties: the earlier trial, as the controller's `BestCheckpoint` does).

`run_job` runs a job on an open link to a controller, with a fresh body per run (so a run
never inherits moved furniture or motor-noise draws from another: trial k of every run gets
noise seed `seed + k − 1`), and returns one JSON-ready line per trial. A link failure
(controller died or stopped answering) raises `JobFailed`: those trials say nothing about the
model and are not recorded.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Callable

from controller.settings import AgentSettings
from simhost.task.episode_runner import EpisodePlan, run_episode
from simhost.task.tasks import Task, task_named
from simhost.task.trial import Body, Link, TrialRecord
from simhost.world.sim_body import SimBodySettings

PATH_DECIMALS = 2  # [m] stored paths are rounded to 1 cm (plots only)
NOISE_FIELDS = ("sigma_omega", "bias_omega", "sigma_v", "bias_v")  # a robot's motor noise, as lines report it


class JobFailed(RuntimeError):
    """A job could not be run to the end; the message says why."""


@dataclass(frozen=True)
class RunSpec:
    """One run of a job: a controller variant for some trials."""

    name: str  # "A1" | "A2" | "full" | "OL" (the `variant` of its trial lines)
    agent: dict  # EpisodeStart.agent
    max_trials: int
    stop_when_learnt: bool


@dataclass(frozen=True)
class EpisodeJob:
    """One episode and its runs. `key` is unique in a results directory (resuming skips it)."""

    key: str
    kind: str  # "bench" | "sweep" | "conformance"
    episode_id: str
    scene_id: str  # a `scene_ids.load_scene` name, or "kinematic" (the small test body)
    start: tuple[float, float, float]  # [m, m, rad]
    goal: tuple[float, float]  # [m]
    geodesic_length: float  # [m]
    success_radius: float  # [m]
    task: Task  # how the trials are scored (its frame limit is the trials')
    runs: tuple[RunSpec, ...]
    body: SimBodySettings  # the robot, its camera and world, whole; its seed is trial 1's (trial k: seed + k − 1)
    keep_paths: bool = True  # return the trials' paths (for Fig. 4-like plots)
    extra: dict = field(default_factory=dict)  # copied into every trial line (e.g. sweep cell)

    @property
    def motor(self) -> str:
        return self.body.motor

    @property
    def max_frames(self) -> int:
        return self.task.max_frames

    def __post_init__(self) -> None:
        if not self.runs:
            raise ValueError(f"runs: expected at least one run for job {self.key!r}")
        if not (math.isfinite(self.geodesic_length) and self.geodesic_length > 0):
            raise ValueError(f"geodesic_length: expected > 0 m, got {self.geodesic_length!r}")


@dataclass(frozen=True)
class JobResult:
    key: str
    lines: list[dict]  # one per trial, in run order then trial order
    paths: dict | None  # the episode ("episode", "scene", "robot", "start", "goal", "success_radius")
    # and "runs": {run name: [{"trial", "outcome", "path", "collision_points"}]}
    frames: int
    wall_s: float  # [s] time spent in trials


RUN_OWNED_SETTINGS = ("variant",)  # each run of the benchmark sets this itself


def bench_runs(max_trials: int = 20, agent: dict | None = None, motor: str = "discrete") -> tuple[RunSpec, ...]:
    """The benchmark's runs on `motor` (module table). `agent`: more controller settings for every
    run (a profile, rules); a run's own variant wins, and OL's unconditional consolidation.

    The full run consolidates as the settings say (the profile's rule: selective in the paper's
    text, weight snapshots in the published Habitat code). When that rule is unconditional learning
    — the published profile on the velocity robot, rule V1: the authors' iGibson runs do not
    consolidate at all — the full run *is* the OL run: one run of `max_trials` trials, never ended
    early, from which first, learnt, CP and OL are all read (`summary.episode_summaries`)."""
    more = dict(agent or {})
    full = {**more, "variant": "full"}
    ol = RunSpec("OL", {**full, "consolidation": "unconditional"}, max_trials, False)
    runs = [RunSpec("A1", {**more, "variant": "A1"}, 1, False), RunSpec("A2", {**more, "variant": "A2"}, 1, False)]
    if AgentSettings.from_mapping(full).for_motor(motor).consolidation != "unconditional":
        runs.append(RunSpec("full", full, max_trials, True))
    return (*runs, ol)


def sweep_runs(trials: int = 20, agent: dict | None = None) -> tuple[RunSpec, ...]:
    """The robustness sweep's runs: the full model (consolidating as its profile says) and A2, all
    trials, never ended early."""
    more = dict(agent or {})
    return (
        RunSpec("full", {**more, "variant": "full"}, trials, False),
        RunSpec("A2", {**more, "variant": "A2"}, trials, False),
    )


def job_from_episode(episode, kind: str, runs: tuple[RunSpec, ...], task: Task, body: SimBodySettings,
                     key: str | None = None, **overrides) -> EpisodeJob:
    """An `EpisodeJob` from a dataset `Episode` (`simhost.task.episodes`) scored by `task`, on `body`
    (whose motor must be the episode's); `overrides` replace any field (e.g. `geodesic_length`)."""
    if body.motor != episode.motor:
        raise ValueError(f"body: settings of the {body.motor} robot for a {episode.motor} episode ({episode.episode_id})")
    fields = dict(
        key=key or f"{episode.motor}/{episode.episode_id}", kind=kind,
        episode_id=episode.episode_id, scene_id=episode.scene_id,
        start=(*episode.start_xy, episode.start_yaw), goal=episode.goal_xy,
        geodesic_length=episode.geodesic_length, success_radius=episode.success_radius,
        task=task, runs=runs, body=body,
    )
    return EpisodeJob(**{**fields, **overrides})


def plan_for(job: EpisodeJob, run: RunSpec) -> EpisodePlan:
    return EpisodePlan(
        job.episode_id, start=job.start, goal=job.goal, motor=job.motor, task=job.task, agent=dict(run.agent),
        geodesic_length=job.geodesic_length, success_radius=job.success_radius,
        max_trials=run.max_trials, stop_when_learnt=run.stop_when_learnt, timing="lockstep",
    )


def make_body(job: EpisodeJob, render_cache=None) -> Body:
    """A fresh body for one run of `job` (pybullet, or the kinematic test body); `render_cache`
    (`simhost.world.render_cache.RenderCache`) is shared by the runs of one job: the same scene,
    the same poses (identical pixels, rendered once)."""
    if job.scene_id == "kinematic":
        from simhost.world.kinematic import KinematicRobot, KinematicSettings, room_with_obstacle

        return KinematicRobot(room_with_obstacle(), KinematicSettings(motor=job.motor, camera=job.body.camera,
                                                                      senses=job.body.senses, seed=job.body.seed))
    from simhost.world.scene_ids import load_scene
    from simhost.world.sim_body import SimBody

    return SimBody(load_scene(job.scene_id), job.body, render_cache)


def trial_line(job: EpisodeJob, run: RunSpec, record: TrialRecord, n_run_trials: int) -> dict:
    """The JSON line of one trial (the fields `summary.py` reads, and what a reader needs)."""
    learning = record.consolidation or {}
    robot = job.body.robot_settings()
    return {
        "key": job.key, "kind": job.kind, "episode": job.episode_id, "scene": job.scene_id,
        "motor": job.motor, "variant": run.name, "trial": record.spec.trial, "trials_in_run": n_run_trials,
        "max_trials": run.max_trials,
        "success": record.outcome == "success", "outcome": record.outcome,
        "spl": round(float(record.spl or 0.0), 6), "path_length": round(record.path_length, 4),
        "geodesic_length": job.geodesic_length, "collisions": record.collisions, "frames": record.frames,
        "consolidated": learning.get("consolidated"), "ltm_changed": learning.get("ltm_changed"),
        "learning_finished": learning.get("learning_finished"),
        "views_learned_left": learning.get("views_learned_left"),
        "views_learned_right": learning.get("views_learned_right"),
        **{name: getattr(robot, name, 0.0) for name in NOISE_FIELDS}, "chassis": robot.chassis,
        "profile": (record.agent or {}).get("profile"),  # what the controller ran, its overrides
        "overrides": {k: v for k, v in (record.agent or {}).items() if k not in ("variant", "profile")},
        "task": job.task.name, "reason": record.reason[:200], "wall_s": round(record.wall_s, 3),
        "renderer": job.body.world.renderer, "image_size": job.body.camera.width,
        "senses": job.body.senses.changes(), **job.extra,
    }


def _path_entry(record: TrialRecord) -> dict:
    r = PATH_DECIMALS
    return {
        "trial": record.spec.trial, "outcome": record.outcome,
        "path": [[round(x, r), round(y, r)] for x, y in record.path],
        "collision_points": [[round(x, r), round(y, r)] for x, y in record.collision_points],
    }


def run_job(link: Link, job: EpisodeJob, log: logging.Logger | None = None,
            on_trial: Callable[[TrialRecord], None] | None = None, timeout_s: float | None = None) -> JobResult:
    """Run every run of `job` over `link`; JobFailed when the link to the controller fails, or
    when a trial ends more than `timeout_s` [s] after the job started."""
    log = log or logging.getLogger("simhost.experiments.jobs")
    lines: list[dict] = []
    paths: dict[str, list] = {}
    frames, wall = 0, 0.0
    started = time.monotonic()
    cache = None if job.scene_id == "kinematic" else _render_cache()

    def each_trial(record: TrialRecord) -> None:
        if on_trial is not None:
            on_trial(record)
        if timeout_s is not None and time.monotonic() - started > timeout_s:
            raise JobFailed(f"{job.key}: job over {timeout_s:.0f} s (stopped after trial {record.spec.trial})")

    for run in job.runs:
        body = make_body(job, cache)
        try:
            records = run_episode(link, body, plan_for(job, run), on_trial=each_trial, log=log)
        except JobFailed:
            raise
        except Exception as exc:  # noqa: BLE001 - the reason goes into the failures file
            raise JobFailed(f"{job.key} run {run.name}: {type(exc).__name__}: {exc}") from exc
        finally:
            close = getattr(body, "close", None)
            if close is not None:
                close()
        broken = [r for r in records if r.link_error]
        if broken:
            raise JobFailed(f"{job.key} run {run.name} trial {broken[0].spec.trial}: {broken[0].reason}")
        lines += [trial_line(job, run, r, len(records)) for r in records]
        frames += sum(r.frames for r in records)
        wall += sum(r.wall_s for r in records)
        if job.keep_paths:
            paths[run.name] = [_path_entry(r) for r in records]
    episode = {"episode": job.episode_id, "scene": job.scene_id, "motor": job.motor, "start": list(job.start),
               "goal": list(job.goal), "success_radius": job.success_radius, "runs": paths}
    return JobResult(key=job.key, lines=lines, paths=episode if job.keep_paths else None, frames=frames, wall_s=wall)


def _render_cache():
    from simhost.world.render_cache import RenderCache

    return RenderCache()


def job_to_dict(job: EpisodeJob) -> dict:
    """Plain data (JSON-ready) that `job_from_dict` turns back into `job`."""
    d = {f.name: getattr(job, f.name) for f in fields(job)}
    return {**d, "runs": [asdict(r) for r in job.runs], "task": job.task.name, "task_frames": job.task.max_frames,
            "body": job.body.to_dict()}


def job_from_dict(d: dict) -> EpisodeJob:
    d = dict(d)
    d["runs"] = tuple(RunSpec(**r) for r in d["runs"])
    d["start"], d["goal"] = tuple(d["start"]), tuple(d["goal"])
    d["task"] = replace(task_named(d["task"]), max_frames=d.pop("task_frames"))
    d["body"] = SimBodySettings.from_dict(d["body"])
    return EpisodeJob(**d)
