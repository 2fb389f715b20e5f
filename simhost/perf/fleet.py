"""Many robots through one router (`python -m simhost fleet --robots N`).

One Zenoh router process (`simhost.transport.router`, loopback, scouting off) and N
controller/body pairs, each pair a soak (`simhost soak --router ...`, its own process with its
own controller process, both Zenoh clients of the router) under its own namespace
`mbcx/fleet<k>`, on its own episodes (pair k starts `episode_stride * k` episodes into the
validation set). The pairs wait at a barrier and start together; each measures `seconds` of
real time as one window. Per robot and overall:

- 30 Hz held: ticks per second in trials (the table's Hz; `ticks_per_s` also counts the gaps
  between trials), deadline misses (a tick more than one period late) and their fraction
  (target ≤ 0.1 %), jitter p99;
- round trip (frame published -> its command at the body) and model step p50/p99;
- CPU % of the pair (controller + body process) and of the router, over the window;
- namespaces kept apart: each body counts the commands it received on `mbcx/<robot>/cmd`, each
  controller the commands it published (its health file); a command from another namespace
  would make a body receive more than its own controller sent (`crossed`), a lost one less.
"""

from __future__ import annotations

import json
import logging
import subprocess
import time
from contextlib import ExitStack
from dataclasses import asdict, dataclass
from pathlib import Path

from protocol.helpers.measurement import machine_info, process_cpu_s
from protocol.transport import free_tcp_endpoint
from simhost.transport.launch import module_process
from simhost.transport.router import router_process
from protocol.messages import CONTROL_HZ, FRAME_SIDE
from simhost.world.camera import DEFAULT_RENDERER

MISS_TARGET = 0.001  # fraction of ticks (the target: ≤ 0.1 % misses at 30 Hz, docs/long-runs.md)


@dataclass(frozen=True)
class FleetSettings:
    robots: int  # N pairs
    out: Path  # the router's and every pair's files
    seconds: float = 60.0  # [s] measured, all pairs running
    size: int = FRAME_SIDE  # [px] camera side (lower it when the cores cannot hold 30 Hz for every pair)
    max_frames: int = 300  # per trial (10 s): a pair's last episode, after the window, ends soon
    max_trials: int = 2
    episode_stride: int = 7  # validation episodes between two pairs' first ones (7 = one scene)
    ready_timeout_s: float = 600.0  # [s] for every pair to be up (N processes starting on 2 cores)
    renderer: str = DEFAULT_RENDERER  # every pair's camera: "auto" | "gl" | "tiny" (`simhost.world.camera`)
    senses: str = "ideal"  # every pair's `--senses` (docs/senses.md)
    sense: tuple[str, ...] = ()  # and its `--sense` overrides

    def __post_init__(self) -> None:
        if not 1 <= self.robots <= 64:
            raise ValueError(f"robots: expected 1..64, got {self.robots}")
        if not self.seconds > 0:
            raise ValueError(f"seconds: expected > 0, got {self.seconds}")


def robot_id(k: int) -> str:
    return f"fleet{k}"


def pair_args(s: FleetSettings, k: int, router: str, barrier: Path) -> list[str]:
    """`python -m simhost soak` for pair k: one window of `seconds`, through the router."""
    out = s.out / robot_id(k)
    return ["--log-level", "WARNING", "soak", "--minutes", repr(s.seconds / 60.0), "--window", repr(s.seconds),
            "--size", str(s.size), "--frames", str(s.max_frames), "--trials", str(s.max_trials),
            "--episode-offset", str(s.episode_stride * k), "--robot-id", robot_id(k), "--router", router,
            "--no-tracemalloc", "--barrier", str(barrier), "--out", str(out), "--json", str(out / "soak.json"),
            "--quiet", "--renderer", s.renderer, "--senses", s.senses,
            *(arg for override in s.sense for arg in ("--sense", override))]


def run_fleet(s: FleetSettings, log: logging.Logger | None = None) -> dict:
    """Start the router and the pairs, measure, and gather (module doc); the JSON-ready results."""
    log = log or logging.getLogger("simhost.fleet")
    s.out.mkdir(parents=True, exist_ok=True)
    barrier = s.out / "barrier"
    barrier.mkdir(exist_ok=True)
    for old in barrier.iterdir():
        old.unlink()
    router = free_tcp_endpoint()
    machine = machine_info()
    with ExitStack() as stack:
        rproc = stack.enter_context(router_process(router, s.out, s.out / "router.log"))
        pairs: list[subprocess.Popen] = []
        for k in range(s.robots):
            (s.out / robot_id(k)).mkdir(exist_ok=True)
            pairs.append(stack.enter_context(module_process(
                "simhost", pair_args(s, k, router, barrier), s.out / f"{robot_id(k)}.log", stop_timeout_s=30)))
        deadline = time.monotonic() + s.ready_timeout_s
        while len(list(barrier.glob("ready-*"))) < s.robots:
            failed = [robot_id(k) for k, p in enumerate(pairs) if p.poll() is not None]
            if failed:
                raise RuntimeError(f"fleet: pair(s) {failed} exited before the start; see {s.out}/<pair>.log")
            if time.monotonic() > deadline:
                raise RuntimeError(f"fleet: not every pair was ready within {s.ready_timeout_s:.0f} s")
            time.sleep(0.2)
        start_at = time.time() + 2.0
        (barrier / "go.tmp").write_text(repr(start_at))
        (barrier / "go.tmp").replace(barrier / "go")
        log.info("fleet: %d pairs ready; measuring %.0f s from %.1f", s.robots, s.seconds, start_at)
        time.sleep(max(0.0, start_at - time.time()))
        router_cpu0, t0 = process_cpu_s(rproc.pid), time.monotonic()
        time.sleep(s.seconds)
        router_cpu1, t1 = process_cpu_s(rproc.pid), time.monotonic()
        for k, proc in enumerate(pairs):
            try:
                proc.wait(timeout=s.max_frames * s.max_trials / CONTROL_HZ + 120.0)
            except subprocess.TimeoutExpired:
                raise RuntimeError(f"fleet: pair {robot_id(k)} did not finish; see {s.out}/{robot_id(k)}.log") from None
        codes = {robot_id(k): p.returncode for k, p in enumerate(pairs)}
    bad = {name: code for name, code in codes.items() if code != 0}
    if bad:
        raise RuntimeError(f"fleet: pair(s) failed {bad}; see {s.out}/<pair>.log")
    rows = [pair_row(robot_id(k), json.loads((s.out / robot_id(k) / "soak.json").read_text()))
            for k in range(s.robots)]
    router_cpu_pct = round(100.0 * (router_cpu1 - router_cpu0) / (t1 - t0), 1)
    return {"machine": {**machine, "load_average_after": machine_info()["load_average"]},
            "settings": {**asdict(s), "out": str(s.out), "rate_hz": CONTROL_HZ, "router": router},
            "robots": rows, "overall": overall(rows, router_cpu_pct)}


def pair_row(name: str, soak: dict) -> dict:
    """One robot's figures: its first window (all pairs running), and its link counts (whole run)."""
    w = soak["windows"][0]
    received = soak["link"]["commands_received"]
    sent = soak["controller_final"].get("stats", {}).get("frames_answered")
    ticks = w["ticks"]
    return {
        "robot_id": name,
        "seconds": w["seconds"],
        "ticks": ticks,
        "ticks_per_s": w["ticks_per_s"],
        "ticks_per_s_in_trials": w["ticks_per_s_in_trials"],
        "deadline_misses": w["deadline_misses"],
        "miss_fraction": round(w["deadline_misses"] / ticks, 6) if ticks else None,
        "jitter_ms_p99": w["jitter_ms_p99"],
        "rtt_ms": w["rtt_ms"],
        "step_us": w["step_us"],
        "frames_unanswered": w["frames_unanswered"],
        "frames_replaced": w["frames_replaced"],
        "deadman_stops": w["deadman_stops"],
        "stale_commands": w["stale_commands"],
        "controller_cpu_pct": w.get("controller_cpu_pct"),
        "body_cpu_pct": w.get("body_cpu_pct"),
        "pair_cpu_pct": round((w.get("controller_cpu_pct") or 0) + (w.get("body_cpu_pct") or 0), 1),
        "commands_received": received,
        "commands_sent_by_own_controller": sent,
        "crossed": None if sent is None else max(0, received - sent),
        "lost": None if sent is None else max(0, sent - received),
        "commands_rejected": soak["link"]["commands_rejected"],
    }


def overall(rows: list[dict], router_cpu_pct: float) -> dict:
    ticks = sum(r["ticks"] for r in rows)
    misses = sum(r["deadline_misses"] for r in rows)
    return {
        "robots": len(rows),
        "ticks": ticks,
        "deadline_misses": misses,
        "miss_fraction": round(misses / ticks, 6) if ticks else None,
        "every_robot_held": all(r["miss_fraction"] is not None and r["miss_fraction"] <= MISS_TARGET for r in rows),
        "worst_miss_fraction": max((r["miss_fraction"] or 0.0) for r in rows),
        "worst_rtt_ms_p99": max((r["rtt_ms"]["p99"] or 0.0) for r in rows),
        "pairs_cpu_pct": round(sum(r["pair_cpu_pct"] for r in rows), 1),
        "router_cpu_pct": router_cpu_pct,
        "namespaces_kept_apart": all(r["crossed"] == 0 and r["commands_rejected"] == 0 for r in rows),
    }


def _num(value, fmt: str) -> str:
    return "-" if value is None else format(value, fmt)


def format_fleet(result: dict) -> str:
    m, o = result["machine"], result["overall"]
    lines = [f"machine: {m['cpu_model']} ({m['cpu_count']} cpus), load average {m['load_average']} at the start,"
             f" {m['load_average_after']} at the end",
             f"{o['robots']} robot(s) through one router, {result['settings']['size']}x{result['settings']['size']} RGB,"
             f" {result['settings']['seconds']:.0f} s measured",
             f"{'robot_id':<8} {'Hz':>6} {'misses':>7} {'miss %':>7} {'jit p99':>8} {'rtt p50/p99 ms':>15}"
             f" {'step p50/p99 us':>16} {'ctl CPU%':>8} {'body CPU%':>9} {'cmds in/own sent':>17} {'crossed':>7}"]
    for r in result["robots"]:
        lines.append(
            f"{r['robot_id']:<8} {_num(r['ticks_per_s_in_trials'], '.2f'):>6} {r['deadline_misses']:>7d}"
            f" {_num(None if r['miss_fraction'] is None else 100 * r['miss_fraction'], '.2f'):>7}"
            f" {_num(r['jitter_ms_p99'], '.2f'):>8} {_num(r['rtt_ms']['p50'], '.2f'):>6} / {_num(r['rtt_ms']['p99'], '<6.2f')}"
            f" {_num(r['step_us']['p50'], '.0f'):>7} / {_num(r['step_us']['p99'], '<6.0f')}"
            f" {_num(r['controller_cpu_pct'], '.1f'):>8} {_num(r['body_cpu_pct'], '.1f'):>9}"
            f" {r['commands_received']:>8d}/{_num(r['commands_sent_by_own_controller'], 'd'):<8} {_num(r['crossed'], 'd'):>7}")
    lines.append(f"overall: misses {o['deadline_misses']} of {o['ticks']} ticks"
                 f" ({_num(None if o['miss_fraction'] is None else 100 * o['miss_fraction'], '.3f')} %), every robot"
                 f" ≤ {100 * MISS_TARGET:.1f} % misses: {o['every_robot_held']}; worst rtt p99 {o['worst_rtt_ms_p99']:.2f} ms;"
                 f" pairs {o['pairs_cpu_pct']:.0f} % CPU, router {o['router_cpu_pct']:.1f} % CPU;"
                 f" no command crossed namespaces: {o['namespaces_kept_apart']}")
    return "\n".join(lines)


def format_scaling(results: list[dict]) -> str:
    """One line per fleet size: the table of `docs/long-runs.md`."""
    lines = [f"{'N':>3} {'worst Hz':>8} {'misses':>7} {'miss %':>7} {'worst miss %':>12} {'worst rtt p99 ms':>16}"
             f" {'pairs CPU%':>10} {'router CPU%':>11} {'<=0.1% each':>11} {'crossed':>7} {'load avg':>9}"]
    for r in results:
        o = r["overall"]
        worst_hz = min(x["ticks_per_s_in_trials"] or 0.0 for x in r["robots"])
        lines.append(
            f"{o['robots']:>3} {worst_hz:>8.2f} {o['deadline_misses']:>7d}"
            f" {_num(None if o['miss_fraction'] is None else 100 * o['miss_fraction'], '.3f'):>7}"
            f" {100 * o['worst_miss_fraction']:>12.3f} {o['worst_rtt_ms_p99']:>16.2f} {o['pairs_cpu_pct']:>10.0f}"
            f" {o['router_cpu_pct']:>11.1f} {str(o['every_robot_held']):>11}"
            f" {sum(x['crossed'] or 0 for x in r['robots']):>7d} {r['machine']['load_average'][0]:>9.2f}")
    return "\n".join(lines)
