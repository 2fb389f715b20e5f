"""The robustness sweep (MODEL.md "Motor perturbation"): one velocity-robot episode, the full
model and A2, 20 trials each (never ended early: the motor noise makes trials differ), over
σ_ω × b_ω. One job per grid cell; trial k of both variants gets motor-noise seed `seed + k − 1`
(a paired comparison).

The paper's episode (start (−6, 2), goal (−1, 0) in its iGibson scene, 5.39 m apart) is not in
our scenes. `default_episode` picks, from our velocity validation set, the episode whose
straight-line distance is nearest 5.39 m among those whose geodesic is ≥ 1.1 × the straight
line (Habitat's threshold of a non-trivial episode: something is in the way, so learning has
something to do). The rule uses geometry only, never results.
"""

from __future__ import annotations

import math

from simhost.evaluation import EpisodeJob, job_from_episode, sweep_runs

SIGMAS = (0.0, 0.05, 0.1, 0.5, 1.0)  # σ_ω of n_ω ~ Lognormal(0, σ_ω²)
BIASES = (-0.5, -0.3, -0.1, 0.0, 0.1, 0.3, 0.5)  # b_ω
PAPER_DISTANCE = math.hypot(-1 - -6, 0 - 2)  # [m] the paper's start → goal, straight line
MIN_RATIO = 1.1  # geodesic / Euclidean


def default_episode(episodes: list):
    """The episode of `episodes` (velocity robot) the module docstring describes."""
    candidates = [e for e in episodes if e.robot == "velocity" and e.geodesic_distance >= MIN_RATIO * e.euclidean_distance]
    if not candidates:
        raise ValueError("episodes: no velocity-robot episode with geodesic ≥ 1.1 × straight line")
    return min(candidates, key=lambda e: (abs(e.euclidean_distance - PAPER_DISTANCE), e.episode_id))


def sweep_jobs(episode, sigmas=SIGMAS, biases=BIASES, trials: int = 20, frames: int = 500,
               seed: int = 0) -> list[EpisodeJob]:
    if episode.robot != "velocity":
        raise ValueError(f"episode: the sweep is for the velocity robot, got a {episode.robot} episode")
    return [
        job_from_episode(episode, "sweep", sweep_runs(trials), frames,
                         key=f"sweep/{episode.episode_id}/sigma={s:g}/bias={b:+g}",
                         sigma_omega=float(s), bias_omega=float(b), seed=seed)
        for s in sigmas for b in biases
    ]
