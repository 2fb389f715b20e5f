"""Controller step benchmark (the README's "Measured" table).

    python -m controller.timing [--json PATH] [--steps N] [--size PX] [--motor velocity|discrete]

Times ``Agent.step`` (RGB frame → command, 64×64 by default or ``--size``; full model of the
velocity robot by default, or ``--motor discrete``: its 32 000 KCs and rule 9's uint8 vision;
learning events injected by a collision every 50 frames), a per-stage breakdown, a naive dense
implementation of the same equations timed in the same run (velocity motor), the MB arena size,
the process RSS and memory growth over 10,000 steps. Prints a summary and optionally writes it as
JSON.

Targets: step p50 ≤ 1 ms, p99 ≤ 2 ms; naive/fast ≥ 50; arena ≤ 4 MB; RSS ≤ 100 MB;
growth 0. Everything runs on one core ("on one core of the development machine"):
OpenCV is set to one thread, and the BLAS thread variables default to 1 before numpy is
first imported (when run as ``python -m controller.timing``; values already set in the
environment are kept and reported). The naive dense matmul is memory-bound and speeds up with
more BLAS threads, which would shrink the ratio: one thread compares like with like.
"""

from __future__ import annotations

import os

# Before numpy's first import (a no-op if numpy is already loaded): one BLAS thread.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import gc  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402
import tracemalloc  # noqa: E402
from collections.abc import Callable, Sequence  # noqa: E402
from typing import Any  # noqa: E402

import cv2  # noqa: E402
import numpy as np  # noqa: E402

from controller import central_complex as cx  # noqa: E402
from controller.agent import Agent, Observation, StepOutput, escape_rules  # noqa: E402
from controller.mushroom_body import kwta  # noqa: E402
from controller.settings import LEFT, RIGHT, AgentSettings  # noqa: E402
from protocol.helpers.atomic_files import write_json  # noqa: E402
from protocol.helpers.cli_errors import OneLineParser, add_debug_option, run_main  # noqa: E402
from protocol.helpers.measurement import machine_info as host_machine_info  # noqa: E402
from protocol.helpers.measurement import percentiles, rss_bytes  # noqa: E402
from protocol.motors import VELOCITY_MODE, motor_kind, motor_names  # noqa: E402

TARGETS = {"p50_us": 1000.0, "p99_us": 2000.0, "ratio": 50.0,
           "arena_bytes": 4 * 1024 * 1024, "rss_bytes": 100 * 1024 * 1024, "growth_bytes": 0}
COLLISION_EVERY = 50  # [frames] one collision (→ two learning events) per this many frames
TRIAL_FRAMES = 500  # [frames] a trial ends (consolidation) after this many frames
GROWTH_STEPS = 10_000  # [frames] for the memory-growth measurement
HIT_DIRECTIONS = (math.pi, -2 * math.pi / 3, 2 * math.pi / 3)  # head-on, left, right


def make_frames(n: int, seed: int, h: int = 64, w: int = 64) -> list[np.ndarray]:
    """Seeded RGB frames with structure: a textured background and a few moving blocks. Block
    sizes and speeds scale with the frame (64 px: as drawn), so a larger frame shows the same scene."""
    rng = np.random.default_rng(seed)
    scale = max(1, min(h, w) // 64)
    base = rng.integers(40, 200, (h, w, 3), dtype=np.uint8)
    base = cv2.GaussianBlur(base, (0, 0), 2.0 * scale)
    blocks = [(rng.integers(0, h), rng.integers(0, w), rng.integers(6, 24) * scale, rng.integers(6, 24) * scale,
               rng.integers(0, 256, 3)) for _ in range(5)]
    frames = []
    for i in range(n):
        img = base.copy()
        for y0, x0, bh, bw, colour in blocks:
            y = int(y0 + 3 * scale * i) % h
            x = int(x0 + 2 * scale * i) % w
            img[y:y + bh, x:x + bw] = colour
        frames.append(img)
    return frames


def make_observations(frames: Sequence[np.ndarray]) -> list[Observation]:
    """A drive along x with a collision every COLLISION_EVERY frames."""
    obs = []
    for t, img in enumerate(frames):
        hit = t % COLLISION_EVERY == COLLISION_EVERY - 1
        direction = HIT_DIRECTIONS[(t // COLLISION_EVERY) % len(HIT_DIRECTIONS)]
        obs.append(Observation(img, 0.01 * t, 0.0, 0.1 * math.sin(0.05 * t), hit, direction))
    return obs


def percentiles_us(samples_ns: Sequence[int]) -> dict[str, float]:
    """p50, p99, mean, max [µs] of durations in ns, unrounded (`protocol.helpers.measurement`)."""
    return percentiles(samples_ns, scale=1e-3, digits=None, unit="_us")  # type: ignore[return-value]


def drive(
    step: Callable[[Observation], Any],
    obs: Sequence[Observation],
    n: int,
    on_trial_end: Callable[[], None],
    samples: list[int] | None = None,
) -> None:
    """Run n steps cycling through ``obs``; trials end every TRIAL_FRAMES frames."""
    clock = time.perf_counter_ns
    for i in range(n):
        o = obs[i % len(obs)]
        t0 = clock()
        step(o)
        t1 = clock()
        if samples is not None:
            samples.append(t1 - t0)
        if (i + 1) % TRIAL_FRAMES == 0:
            on_trial_end()


class _Episode:
    """Trial bookkeeping around an agent for the benchmark loops."""

    def __init__(self, agent: Agent, motor: str) -> None:
        self.agent = agent
        self.trial = 1
        self.end_ns: list[int] = []
        agent.start_episode((100.0, 0.0), 0.2, motor)
        agent.start_trial(self.trial)

    def end(self) -> None:
        t0 = time.perf_counter_ns()
        self.end_quietly()
        self.end_ns.append(time.perf_counter_ns() - t0)

    def end_quietly(self) -> None:
        """End the trial and start the next without recording anything (growth run)."""
        self.agent.end_trial(False, 5.0)
        self.trial += 1
        self.agent.start_trial(self.trial)


def stage_breakdown(agent: Agent, frames: Sequence[np.ndarray], n: int) -> dict[str, float]:
    """p50 [µs] of each stage of the full model on the same frames."""
    mb = agent.mushroom_body
    vision = agent.vision
    winners = np.empty(mb.k, np.int32)
    scratch = np.empty(mb.n_kc, np.int32)  # as the MB's own (kwta)
    w_at = np.empty((2, mb.k), np.float32)
    times: dict[str, list[int]] = {"vision": [], "pn_to_kc": [], "kwta": [], "mbon": [],
                                   "cx": []}
    clock = time.perf_counter_ns
    for i in range(n):
        img = frames[i % len(frames)]
        t0 = clock()
        x = vision(img)
        t1 = clock()
        act = mb.activate(x)
        t2 = clock()
        kwta(act, mb.k, scratch, winners)
        t3 = clock()
        np.take(mb.w, winners, axis=1, out=w_at, mode="clip")
        z_l = float(w_at[LEFT].sum()) / mb.k
        z_r = float(w_at[RIGHT].sum()) / mb.k
        t4 = clock()
        phi = cx.mb_modulation(z_l, z_r)
        d = cx.steering_error(cx.goal_direction(0.0, 0.0, 5.0, 1.0), 0.1, phi)
        cx.motor_velocity(d)
        t5 = clock()
        for name, dt in zip(times, (t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4)):
            times[name].append(dt)
    return {name: float(np.median(v)) / 1e3 for name, v in times.items()}


class NaiveAgent:
    """The same equations written densely: float32 M (n_kc × n_pn) matmul, argsort kWTA,
    dense W y matmul, dense depression with full copies of past W. Shares ``Vision`` and the
    CX functions with the fast agent, so the ratio measures the MB implementation."""

    def __init__(self, agent: Agent) -> None:
        mb = agent.mushroom_body
        kc, pn = mb.synapses()
        self.m = np.zeros((mb.n_kc, mb.n_pn), np.float32)
        self.m[kc, pn] = 1.0
        self.k = mb.k
        self.alpha = float(agent.settings.alpha)
        self.vision = agent.vision
        self.w = np.ones((2, mb.n_kc), np.float32)
        rules = agent.settings.for_motor("velocity")  # the rules the fast agent runs (velocity motor)
        self.tau_d = rules.rule("tau_d")
        self.escape_shape = rules.rule("escape_shape")
        self.escape_rules = escape_rules(rules, "velocity")
        self.history: list[tuple[np.ndarray, np.ndarray]] = []
        self.goal = (100.0, 0.0)
        self.t = -1
        self.escape: cx.EscapePlan | None = None

    def start_trial(self) -> None:
        self.history.clear()
        self.t = -1
        self.escape = None

    def step(self, obs: Observation) -> tuple[float, float]:
        self.t += 1
        x = self.vision(obs.image)
        q = np.rint(np.clip(x, 0.0, 1.0) * 255.0).astype(np.float32)
        act = self.m @ q
        order = np.argsort(-act, kind="stable")  # ties: lower index first
        y = np.zeros(act.size, np.float32)
        y[order[: self.k]] = 1.0
        z = self.w @ y / self.k
        self.history.append((y, self.w.copy()))
        if len(self.history) > self.tau_d + 1:
            self.history.pop(0)
        phi = cx.mb_modulation(float(z[0]), float(z[1]))
        d = np.zeros(2, np.float32)
        if obs.collision_hit:
            self.escape = cx.plan_escape(self.t, obs.collision_direction, obs.heading, self.escape_rules)
            d[cx.collision_side(obs.collision_direction, obs.heading)] = 1.0
        elif self.escape is not None and self.t - self.escape.t_c >= self.escape.frames:
            d[1 - self.escape.side] = 1.0
            self.escape = None
        if self.escape is not None:
            e = self.escape
            theta = cx.escape_target(e.gamma_c, e.gamma_e, self.t - e.t_c, e.frames, self.escape_shape)
        else:
            theta = cx.goal_direction(obs.x, obs.y, *self.goal)
        if d.any() and len(self.history) == self.tau_d + 1:
            y_past, w_past = self.history[0]
            self.w = np.maximum(self.w - self.alpha * np.outer(d, y_past) * w_past, 0.0)
        return cx.motor_velocity(cx.steering_error(theta, obs.heading, phi))


def machine_info() -> dict[str, Any]:
    return {**host_machine_info(), "numpy": np.__version__, "opencv": cv2.__version__,
            "opencv_threads": cv2.getNumThreads()}


def run(steps: int, naive_steps: int, growth_steps: int, seed: int, n_kc: int | None = None,
        size: int = 64, motor: str = "velocity") -> dict[str, Any]:
    """The figures of the module docstring; `n_kc` (k = 1 % of it) replaces the profile's MB size
    for the motor (velocity 10 000, discrete 32 000); `size` [px] the side of the input frames
    (256: the authors' released code's); `motor` the robot whose rules run (the naive dense
    implementation is the velocity motor's, so it runs for ``velocity`` only)."""
    cv2.setNumThreads(1)
    # 400 distinct frames at 64 px; fewer at a larger size so that the benchmark's own frames
    # (400 × 256² × 3 B = 79 MB) do not count as the controller's RSS
    frames = make_frames(max(25, 400 * 64 * 64 // (size * size)), seed, size, size)
    obs = make_observations([frames[t % len(frames)] for t in range(400)])  # 400 steps of collisions
    rss_start = rss_bytes()
    agent = Agent(AgentSettings() if n_kc is None else AgentSettings(n_kc=n_kc, k=n_kc // 100), motor)
    episode = _Episode(agent, motor)
    drive(agent.step, obs, 300, episode.end)  # warm-up
    samples: list[int] = []
    events = [0]

    def counted(o: Observation) -> StepOutput:
        out = agent.step(o)
        events[0] += out.learned[0] + out.learned[1]
        return out

    drive(counted, obs, steps, episode.end, samples)
    fast = percentiles_us(samples)
    fast["learning_events"] = events[0]
    fast["end_trial_p50_us"] = float(np.median(episode.end_ns)) / 1e3 if episode.end_ns else 0.0
    stages = stage_breakdown(agent, frames, min(steps, 2000))

    gc.collect()
    rss_before = rss_bytes()
    tracemalloc.start()
    drive(agent.step, obs, 500, episode.end_quietly)  # let tracemalloc's tables settle
    gc.collect()
    traced_before = tracemalloc.get_traced_memory()[0]
    drive(agent.step, obs, growth_steps, episode.end_quietly)
    gc.collect()
    traced_after = tracemalloc.get_traced_memory()[0]
    tracemalloc.stop()
    rss_after = rss_bytes()

    naive_stats: dict[str, float] | None = None
    if motor_kind(motor).mode == VELOCITY_MODE:  # the naive agent implements the velocity mode's rules
        naive = NaiveAgent(agent)
        naive_samples: list[int] = []
        drive(naive.step, obs, 5, naive.start_trial)
        drive(naive.step, obs, naive_steps, naive.start_trial, naive_samples)
        naive_stats = percentiles_us(naive_samples)
        del naive
        gc.collect()

    return {
        "n_kc": agent.mushroom_body.n_kc,
        "fast": fast,
        "stages_p50_us": stages,
        "naive": naive_stats,
        "ratio_p50": naive_stats["p50_us"] / fast["p50_us"] if naive_stats else None,
        "arena_bytes": agent.arena_nbytes(),
        "vision_buffer_bytes": agent.vision.nbytes(),
        "rss_bytes": rss_after,
        "rss_before_agent_bytes": rss_start,
        "growth": {"steps": growth_steps, "rss_bytes": rss_after - rss_before,
                   "tracemalloc_bytes": traced_after - traced_before},
        "machine": machine_info(),
        "targets": TARGETS,
        "settings": {"steps": steps, "naive_steps": naive_steps, "seed": seed,
                     "collision_every": COLLISION_EVERY, "trial_frames": TRIAL_FRAMES,
                     "frame": f"{size}x{size} RGB", "motor": motor,
                     "pn_mapping": agent.settings.for_motor(motor).rule("pn_mapping")},
    }


def summary(r: dict[str, Any]) -> str:
    f, n, g, s = r["fast"], r["naive"], r["growth"], r["stages_p50_us"]
    mb = 1024 * 1024

    def mark(ok: bool) -> str:
        return "ok" if ok else "MISSED"

    lines = [
        f"machine: {r['machine']['cpu_model']} ({r['machine']['cpu_count']} cpus), "
        f"{r['machine']['platform']}, numpy {r['machine']['numpy']}, "
        f"opencv {r['machine']['opencv']} ({r['machine']['opencv_threads']} thread), "
        f"env {r['machine']['env']}",
        f"step ({r['settings']['motor']} full model, {r['n_kc']} KCs, {r['settings']['pn_mapping']} PN mapping, "
        f"{r['settings']['frame']} frames, {f['n']} steps, {f['learning_events']} learning events): "
        f"p50 {f['p50_us']:.0f} µs [{mark(f['p50_us'] <= TARGETS['p50_us'])}], "
        f"p99 {f['p99_us']:.0f} µs [{mark(f['p99_us'] <= TARGETS['p99_us'])}], "
        f"mean {f['mean_us']:.0f} µs, max {f['max_us']:.0f} µs; "
        f"end_trial p50 {f['end_trial_p50_us']:.0f} µs",
        "stages p50: " + ", ".join(f"{k} {v:.0f} µs" for k, v in s.items()),
        (f"naive dense ({n['n']} steps): p50 {n['p50_us'] / 1e3:.1f} ms, "
         f"p99 {n['p99_us'] / 1e3:.1f} ms; ratio {r['ratio_p50']:.0f}x "
         f"[{mark(r['ratio_p50'] >= TARGETS['ratio'])}]") if n else
        "naive dense: not run (it implements the velocity motor's rules)",
        f"arena {r['arena_bytes'] / mb:.2f} MiB "
        f"[{mark(r['arena_bytes'] <= TARGETS['arena_bytes'])}]"
        f" (+ vision buffers {r['vision_buffer_bytes'] / 1024:.0f} KiB); "
        f"RSS {r['rss_bytes'] / mb:.1f} MiB [{mark(r['rss_bytes'] <= TARGETS['rss_bytes'])}]",
        f"growth over {g['steps']} steps: RSS {g['rss_bytes']} B, tracemalloc "
        f"{g['tracemalloc_bytes']} B [{mark(g['tracemalloc_bytes'] <= 0 and g['rss_bytes'] <= 0)}]",
    ]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = OneLineParser(prog="python -m controller.timing", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--json", metavar="PATH", help="also write the figures as JSON")
    parser.add_argument("--steps", type=int, default=3000, help="timed steps (default 3000)")
    parser.add_argument("--naive-steps", type=int, default=60,
                        help="timed steps of the naive dense implementation (default 60)")
    parser.add_argument("--growth-steps", type=int, default=GROWTH_STEPS,
                        help=f"steps of the memory-growth run (default {GROWTH_STEPS})")
    parser.add_argument("--seed", type=int, default=0, help="frame seed (default 0)")
    parser.add_argument("--n-kc", type=int, default=None, metavar="N",
                        help="Kenyon cells (k = N/100); default the profile's for the motor: velocity"
                             " 10 000, discrete 32 000 (the paper's)")
    parser.add_argument("--motor", choices=motor_names(), default="velocity",
                        help="the robot whose rules run (default velocity; discrete: rule 9's uint8 vision)")
    parser.add_argument("--size", type=int, default=64, metavar="PX",
                        help="[px] side of the input frames (default 64; 256 = the authors' released code's)")
    add_debug_option(parser)
    args = parser.parse_args(argv)
    if not 8 <= args.size <= 1024:
        parser.error(f"--size: expected 8 to 1024 px, got {args.size}")
    if args.steps < 1 or args.naive_steps < 1 or args.growth_steps < 1:
        parser.error("--steps, --naive-steps and --growth-steps must be ≥ 1")
    if args.n_kc is not None and args.n_kc < 100:
        parser.error(f"--n-kc: expected ≥ 100 (k = N/100 ≥ 1), got {args.n_kc}")
    result = run(args.steps, args.naive_steps, args.growth_steps, args.seed, args.n_kc, args.size, args.motor)
    print(summary(result))
    if args.json:
        write_json(args.json, result, indent=2, newline=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(run_main("controller.timing", main))
