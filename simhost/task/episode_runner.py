"""An episode's trials over the protocol (docs/model.md §8, "End of learning").

The task layer: it knows episodes, trials, how they are scored (the named task, `tasks.py`) and
when learning has ended; it does not know the transport (the link passed in: Zenoh's
`protocol.robot_link` or the in-process `inproc`), pybullet (that is the body passed in) or the
controller (its settings travel as plain data in `EpisodeStart.agent`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, replace
from typing import Callable, Sequence

from protocol.declared_senses import DeclaredSenses
from protocol.messages import EpisodeStart
from simhost.task.tasks import Task
from simhost.task.trial import Body, Link, TrialRecord, TrialSpec, run_trial


@dataclass(frozen=True)
class EpisodePlan:
    """One episode: what the body needs to run its trials."""

    episode_id: str
    start: tuple[float, float, float]  # [m, m, rad]
    goal: tuple[float, float]  # [m]
    motor: str  # a registered motor kind (`protocol.motors`)
    task: Task  # how its trials are scored: success rule, stop radius, frame limit (`tasks.py`)
    geodesic_length: float | None = None  # [m]
    success_radius: float | None = None  # [m] the episode's own; None: the task's
    max_trials: int = 20
    stop_when_learnt: bool = True  # end early once long-term memory did not change after a trial
    timing: str = "lockstep"
    agent: dict | None = None  # controller settings for this episode (variant, ...)

    @property
    def radius(self) -> float:
        """[m] the success radius the trials are scored with."""
        return self.success_radius if self.success_radius is not None else self.task.success_radius

    def episode_start(self, resume: bool = False, senses: DeclaredSenses | None = None) -> EpisodeStart:
        """The controller's `EpisodeStart`: its stop radius is the task's where the task stops the
        trial there (`end_within`), else the score's radius; `senses`, what the body declares it senses."""
        return EpisodeStart(episode_id=self.episode_id, goal=self.goal,
                            success_radius=self.task.stop_radius or self.radius,
                            max_frames=self.task.max_frames, motor=self.motor,  # type: ignore[arg-type]
                            agent=self.agent, resume=resume, senses=senses)


def run_episode(
    link: Link,
    body: Body,
    plan: EpisodePlan,
    on_trial: Callable[[TrialRecord], None] | None = None,
    log: logging.Logger | None = None,
    reconnect: Callable[[TrialRecord], bool] | None = None,
) -> list[TrialRecord]:
    """Start the episode on the controller and run its trials; returns one record per trial.

    A trial that ended because the link failed (`record.link_error`) ends the episode, unless
    `reconnect(record)` restores the link and returns True (`recovery.ResumeAfterLinkLoss`: the
    controller is back and resumed the episode from its memory): that trial then runs again."""
    log = log or logging.getLogger("simhost.task.episode_runner")
    task = plan.task
    started = link.control(plan.episode_start(senses=getattr(body, "declared_senses", None)))  # a body may declare
    spec = TrialSpec(
        episode_id=plan.episode_id, trial=1, start=plan.start, goal=plan.goal,
        success_radius=plan.radius, max_frames=task.max_frames,
        success_rule=task.success_rule, stop_radius=task.stop_radius,
        geodesic_length=plan.geodesic_length, timing=plan.timing,  # type: ignore[arg-type]
    )
    records: list[TrialRecord] = []
    next_seq = 0
    trial = 1
    while trial <= plan.max_trials:
        # Frame seqs keep increasing over the episode, so a message of trial k that arrives late
        # can never pass for one of trial k + 1 (the protocol allows a restart; this is safer).
        record = run_trial(link, body, replace(spec, trial=trial), first_seq=next_seq)
        record.agent = started.agent
        next_seq = record.next_seq
        records.append(record)
        if on_trial is not None:
            on_trial(record)
        if record.link_error:  # the controller failed; a stop outside the goal is only a failed trial
            if reconnect is not None and reconnect(record):
                log.warning("episode %s trial %d aborted (%s); link restored, the trial runs again",
                            plan.episode_id, trial, record.reason)
                continue
            log.error("episode %s trial %d aborted: %s", plan.episode_id, trial, record.reason)
            break
        finished = bool(record.consolidation and record.consolidation["learning_finished"])
        if plan.stop_when_learnt and finished and trial > 1:
            break
        trial += 1
    return records


def learnt_index(records: list[TrialRecord]) -> int:
    """docs/model.md: "learnt" = the last trial before SPL first drops, or the last trial."""
    return learnt_position([r.spl or 0.0 for r in records])


def learnt_position(spls: Sequence[float]) -> int:
    """Index of "learnt" in a run's trial SPLs: the trial before the first strict drop, or the last."""
    for i in range(1, len(spls)):
        if spls[i] < spls[i - 1]:
            return i - 1
    return len(spls) - 1
