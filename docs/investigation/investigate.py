"""Investigation of the discrete robot's failures (docs/investigation/README.md).

Two measurements, each writing JSON (and PNG figures) under an output directory:

``views``   open loop, rendered views only. For several PN mappings (signed DoG → [0, 1]) and
            both camera heights: KC winner overlap vs rotation and vs translation, overlap of
            unrelated views, novel-view z after m learnt views (the Bloom filter), the fan-in
            bias of the winners, and the adjacent-heading φ jumps that make discrete 2-cycles
            (traps) possible.
``closed``  closed loop, in-process (the one trial loop, `simhost.task.trial.run_trial`, over
            the in-process link: the real controller session, no Zenoh): A2 (1 trial) and the
            full model (5 trials, selective consolidation) on the designed scene
            ``obstacle_between`` and a sample of the standard discrete episodes, for each
            configuration (mapping, φ low-pass, escape profile); counts 2-cycles.
``figures`` redraws the figures from the JSON.

Usage::

    python docs/investigation/investigate.py views  --out docs/figures/investigation
    python docs/investigation/investigate.py closed --out docs/figures/investigation --episodes 10
    python docs/investigation/investigate.py figures --out docs/figures/investigation

The PN mappings here are research copies; ``squared`` is checked against
``controller.vision.Vision`` (bit-identical) before anything is measured.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Callable

import cv2
import numpy as np

from controller.agent import Agent
from controller.mushroom_body import MushroomBody, draw_connectivity
from controller.settings import AgentSettings
from controller.vision import Vision
from protocol.helpers.atomic_files import write_json
from protocol.helpers.cli_errors import OneLineParser, run_main
from protocol.messages import Command, EpisodeStart
from simhost.task.datasets import standard_dataset
from simhost.task.trial import TrialSpec, run_trial
from simhost.transport.inproc import InprocLink, InprocSettings
from protocol.motors import DISCRETE_MODE
from simhost.world.motors import sim_motor
from simhost.world.camera import CameraSettings
from simhost.world.engine import WorldSettings
from simhost.world.occupancy import is_navigable, sample_navigable_point
from simhost.world.scene_ids import load_scene
from simhost.world.designed_scenes import designed_scene
from simhost.world.sim_body import SimBody, SimBodySettings

SIDE = 33
MAPPINGS = ("squared", "abs", "affine", "rank", "topq", "published")
TOPQ_FRACTION = 0.10  # top-q mapping keeps the strongest 10 % of the 1089 PNs


# ------------------------------------------------------------------ PN mappings
def _dog(image: np.ndarray) -> np.ndarray:
    """Signed DoG of the grey frame, as controller.vision computes it (float32)."""
    grey = cv2.cvtColor(image.astype(np.float32), cv2.COLOR_RGB2GRAY) * np.float32(1 / 255)
    c = cv2.GaussianBlur(grey, (0, 0), 1.0, borderType=cv2.BORDER_REFLECT)
    s = cv2.GaussianBlur(grey, (0, 0), 2.0, borderType=cv2.BORDER_REFLECT)
    return c - s


def _area(a: np.ndarray) -> np.ndarray:
    return cv2.resize(a, (SIDE, SIDE), interpolation=cv2.INTER_AREA)


def _by_max(a: np.ndarray) -> np.ndarray:
    m = float(a.max())
    return np.zeros_like(a) if m < 1e-12 else a / np.float32(m)


def pn_vector(image: np.ndarray, mapping: str) -> np.ndarray:
    """x ∈ [0, 1]^1089 for one RGB frame under ``mapping``.

    squared: area(D²)/max (current default)      abs: area(|D|)/max
    affine:  0.5 + 0.5·area(D)/max|area(D)|      rank: per-frame rank of area(|D|), ∈ [0, 1]
    topq:    area(|D|)/max on the top 10 % PNs of the frame, 0 elsewhere (graded, sparse)
    published: what the authors' Habitat code computes (a description of its behaviour):
             both Gaussians on the uint8 grey frame with uint8 results, their difference
             in uint8 arithmetic (negative values wrap to 256 − |D|), bilinear resize to
             33×33, raw 0..255 values as PN rates (here /255, the same integers in our MB).
    """
    if mapping == "published":
        grey = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
        size = 13  # int(6 · max(σ_c, σ_s)) + 1
        kc = cv2.getGaussianKernel(size, 1.0); ks = cv2.getGaussianKernel(size, 2.0)
        c = cv2.filter2D(grey, -1, kc * kc.T); s_ = cv2.filter2D(grey, -1, ks * ks.T)
        view = cv2.resize(c - s_, (SIDE, SIDE))  # uint8 wrap-around, INTER_LINEAR
        return (view.astype(np.float32) / np.float32(255)).reshape(-1)
    d = _dog(image)
    if mapping == "squared":
        x = _by_max(_area(d * d))
    elif mapping == "abs":
        x = _by_max(_area(np.abs(d)))
    elif mapping == "affine":
        a = _area(d)
        m = float(np.abs(a).max())
        x = np.full_like(a, 0.5) if m < 1e-12 else 0.5 + 0.5 * a / np.float32(m)
    elif mapping == "rank":
        a = _area(np.abs(d)).reshape(-1)
        order = np.argsort(a, kind="stable")
        r = np.empty(a.size, np.float32)
        r[order] = np.arange(a.size, dtype=np.float32) / np.float32(a.size - 1)
        x = r
    elif mapping == "topq":
        a = _by_max(_area(np.abs(d))).reshape(-1)
        n_keep = int(round(TOPQ_FRACTION * a.size))
        thr = np.partition(a, a.size - n_keep)[a.size - n_keep]
        x = np.where(a >= thr, a, np.float32(0.0))
    else:
        raise ValueError(f"mapping: expected one of {MAPPINGS}, got {mapping!r}")
    return np.ascontiguousarray(x, np.float32).reshape(-1)


def check_squared_matches_vision(image: np.ndarray) -> None:
    v = Vision(AgentSettings())(image).copy()
    mine = pn_vector(image, "squared")
    if not np.allclose(v, mine, atol=1e-6):
        raise AssertionError(f"squared mapping differs from controller.vision: {np.abs(v - mine).max()}")


# ------------------------------------------------------------------ view sampling
def sample_views(robot: str, scenes: list[str], n_pos: int, seed: int, size: int = 64,
                 headings: int = 36, translations=(0.05, 0.1, 0.25, 0.5, 1.0)) -> dict:
    """Render, per scene, n_pos free positions × `headings` headings, and translations
    forward along a random heading. Returns images grouped by position."""
    rng = np.random.default_rng(seed)
    out = []
    for sid in scenes:
        scene = designed_scene(sid) if sid in ("obstacle_between", "one_wall", "empty_room") else load_scene(sid)
        grid = sim_motor(robot).grid(scene)
        body = SimBody(scene, SimBodySettings(motor=robot, camera=CameraSettings(size, size), world=WorldSettings(renderer="tiny")))
        for _ in range(n_pos):
            x, y = sample_navigable_point(grid, rng)
            h0 = float(rng.uniform(-math.pi, math.pi))
            rot = []
            for i in range(headings):
                body.reset(x, y, h0 + 2 * math.pi * i / headings)
                rot.append(body.sense().image.copy())
            trans = []
            for d in translations:
                tx, ty = x + d * math.cos(h0), y + d * math.sin(h0)
                ok = all(is_navigable(grid, x + f * d * math.cos(h0), y + f * d * math.sin(h0))
                         for f in np.linspace(0, 1, 11))
                if not ok:
                    trans.append(None)
                    continue
                body.reset(tx, ty, h0)
                trans.append(body.sense().image.copy())
            out.append({"scene": sid, "xy": (float(x), float(y)), "h0": h0, "rot": rot, "trans": trans})
        body.close()
    return {"positions": out, "translations": list(translations), "headings": headings}


# ------------------------------------------------------------------ open-loop measurements
def _codes(mb: MushroomBody, images: list, mapping: str) -> list:
    res = []
    for im in images:
        if im is None:
            res.append(None)
            continue
        w = np.empty(mb.k, np.int32)
        mb.code(pn_vector(im, mapping), w)
        res.append(w.copy())
    return res


def _ov(a: np.ndarray, b: np.ndarray, k: int) -> float:
    return len(np.intersect1d(a, b, assume_unique=True)) / k


def measure_views(views: dict, mapping: str, seed: int = 0) -> dict:
    settings = AgentSettings()
    mb = MushroomBody(settings)
    k, n_kc = settings.k, settings.n_kc
    fan_in, _ = draw_connectivity(settings.n_pn, settings.n_kc, settings.pn_per_kc, settings.seed)
    H = views["headings"]
    pos = views["positions"]
    rot_codes = [_codes(mb, p["rot"], mapping) for p in pos]
    tr_codes = [_codes(mb, p["trans"], mapping) for p in pos]
    # overlap vs rotation: steps of 360/H degrees, 0..90°
    n_steps = int(round(90 / (360 / H)))
    rot = []
    for s in range(0, n_steps + 1):
        vals = [_ov(c[i], c[(i + s) % H], k) for c in rot_codes for i in range(H)]
        rot.append([s * 360 / H, float(np.mean(vals)), float(np.percentile(vals, 10)), float(np.percentile(vals, 90))])
    # overlap vs translation (base = heading index 0, the translation heading)
    trans = []
    for j, d in enumerate(views["translations"]):
        vals = [_ov(c[0], t[j], k) for c, t in zip(rot_codes, tr_codes) if t[j] is not None]
        trans.append([d, float(np.mean(vals)) if vals else None, len(vals)])
    # unrelated views: different positions (same scene / other scene)
    rng = np.random.default_rng(seed)
    same, other = [], []
    for _ in range(600):
        a, b = rng.choice(len(pos), 2, replace=False)
        va = rot_codes[a][rng.integers(H)]
        vb = rot_codes[b][rng.integers(H)]
        (same if pos[a]["scene"] == pos[b]["scene"] else other).append(_ov(va, vb, k))
    # fan-in bias
    all_codes = [c for cs in rot_codes for c in cs]
    freq = np.zeros(n_kc, np.int64)
    for c in all_codes:
        freq[c] += 1
    n_views = len(all_codes)
    winners_fan = np.concatenate([fan_in[c] for c in all_codes])
    top1 = int(np.ceil(0.01 * n_kc))  # KCs 0..top1-1 have the highest fan-in
    share_top1 = float(np.mean(np.concatenate(all_codes) < top1))
    frequent = freq > 0.5 * n_views
    fan = {
        "mean_fan_in_all": float(fan_in.mean()),
        "mean_fan_in_winners": float(winners_fan.mean()),
        "share_winners_in_top1pct_fanin": share_top1,
        "kcs_winning_in_over_half_of_views": int(frequent.sum()),
        "share_of_winners_from_those": float(freq[frequent].sum() / (n_views * k)),
        "distinct_kcs_ever_winning": int((freq > 0).sum()),
        "n_views": n_views,
        "win_rate_by_fanin": _win_rate_by_fanin(fan_in, freq, n_views),
    }
    # Bloom filter: novel-view z after m learnt views (learnt: one random heading at
    # positions of set A; novel: every heading at positions of set B, other positions)
    ms = [1, 2, 4, 8, 16, 32, 64, 100]
    novelty = []
    idx = np.arange(len(pos))
    for m in ms:
        zs, zs_near = [], []
        for rep in range(5):
            r = np.random.default_rng(1000 * rep + m)
            perm = r.permutation(idx)
            B = perm[:max(1, len(idx) // 4)]
            A = perm[len(B):]
            learnt = [rot_codes[int(r.choice(A))][int(r.integers(H))] for _ in range(m)]
            dep = np.zeros(n_kc, bool)
            for c in learnt:
                dep[c] = True
            for b in B:
                for c in rot_codes[b]:
                    zs.append(1 - dep[c].mean())
            # z of the view 10° away from a learnt view (same position)
            for _ in range(20):
                a = int(r.choice(A)); i = int(r.integers(H))
                dep2 = dep.copy(); dep2[rot_codes[a][i]] = True
                zs_near.append(1 - dep2[rot_codes[a][(i + 1) % H]].mean())
        novelty.append([m, float(np.mean(zs)), float(np.percentile(zs, 10)), float(np.min(zs)),
                        float((1 - k / n_kc) ** m), float(np.mean(zs_near))])
    # φ jumps between adjacent headings and 2-cycle traps
    traps = {sc: _trap_stats(rot_codes, pos, sc, n_kc, H, seed) for sc in ("random4", "random20", "escape")}
    return {"mapping": mapping, "rotation": rot, "translation": trans,
            "unrelated_same_scene": [float(np.mean(same)), len(same)],
            "unrelated_other_scene": [float(np.mean(other)) if other else None, len(other)],
            "fan_in": fan, "novelty": novelty, "traps": traps,
            "sparsity_mean_x": float(np.mean([pn_vector(p["rot"][0], mapping).mean() for p in pos]))}


def _win_rate_by_fanin(fan_in: np.ndarray, freq: np.ndarray, n_views: int) -> list:
    out = []
    for f in range(int(fan_in.min()), int(fan_in.max()) + 1):
        sel = fan_in == f
        if sel.sum() >= 20:
            out.append([f, int(sel.sum()), float(freq[sel].mean() / n_views)])
    return out


def phi_profile(codes: list, dep_l: np.ndarray, dep_r: np.ndarray) -> np.ndarray:
    """φ(σ_i) [deg] for the headings of one position, given depressed KC masks."""
    return np.array([180.0 * ((1 - dep_l[c].mean()) - (1 - dep_r[c].mean())) for c in codes])


def trap_fraction(phi_deg: np.ndarray, step_deg: float, band_deg: float = 10.0) -> tuple[float, float]:
    """(fraction of goal directions for which some adjacent heading pair is a 2-cycle,
    fraction of adjacent pairs with |Δφ| ≥ band). Headings σ_i = i·step (relative).

    Pair (i, i+1) is a 2-cycle when g_i = e_i + φ_i ≥ band (turn left onto σ_{i+1}) and
    g_{i+1} = e_i − step + φ_{i+1} ≤ −band (turn right back), e_i = wrap(θ* − σ_i).
    """
    H = len(phi_deg)
    thetas = np.arange(0, 360, 1.0)
    trapped = np.zeros(thetas.size, bool)
    for i in range(H):
        j = (i + 1) % H
        e = (thetas - i * step_deg + 180) % 360 - 180
        g_i = ((e + phi_deg[i]) + 180) % 360 - 180
        g_j = ((e - step_deg + phi_deg[j]) + 180) % 360 - 180
        trapped |= (g_i >= band_deg) & (g_j <= -band_deg)
    jumps = np.abs(np.diff(np.concatenate([phi_deg, phi_deg[:1]])))
    return float(trapped.mean()), float(np.mean(jumps >= band_deg))


def _trap_stats(rot_codes, pos, scenario: str, n_kc: int, H: int, seed: int) -> dict:
    """Traps at each position for learnt memories of three kinds:
    random4 / random20: 2 / 10 views from other positions learnt left and as many right;
    escape: a collision view learnt left at heading h and the escape-end view at h − 90°
    learnt right, both at the same position (what one left collision + escape writes), and
    the measurement at that same position."""
    rng = np.random.default_rng(seed + 7)
    step = 360 / H
    fr, jp, maxjump = [], [], []
    for a in range(len(pos)):
        dep_l = np.zeros(n_kc, bool)
        dep_r = np.zeros(n_kc, bool)
        if scenario.startswith("random"):
            m = 2 if scenario == "random4" else 10
            others = [b for b in range(len(pos)) if b != a]
            for side in (dep_l, dep_r):
                for _ in range(m):
                    b = int(rng.choice(others))
                    side[rot_codes[b][int(rng.integers(H))]] = True
        else:
            i = int(rng.integers(H))
            dep_l[rot_codes[a][i]] = True
            dep_r[rot_codes[a][(i - int(round(90 / step))) % H]] = True
        phi = phi_profile(rot_codes[a], dep_l, dep_r)
        f, j = trap_fraction(phi, step)
        fr.append(f); jp.append(j)
        maxjump.append(float(np.max(np.abs(np.diff(np.concatenate([phi, phi[:1]]))))))
    return {"trap_fraction_mean": float(np.mean(fr)), "positions_with_trap": float(np.mean(np.array(fr) > 0)),
            "pairs_jump_ge_10deg": float(np.mean(jp)), "max_jump_median_deg": float(np.median(maxjump))}


# ------------------------------------------------------------------ closed loop
class _MappedVision:
    """Drop-in for Agent._vision with another PN mapping."""

    def __init__(self, mapping: str) -> None:
        self.mapping = mapping

    def __call__(self, image: np.ndarray) -> np.ndarray:
        return pn_vector(image, self.mapping)


class PublishedActionFilter:
    """The authors' Habitat agents pass every action through an anti-oscillation rule (a
    description of its behaviour, in all their discrete agents, A1/A2/full): a turn right
    after a left (or left after right) becomes "forward"; after 9 identical turns in a row
    the next action is "forward". History of 9 actions, initialised to "forward" per trial."""

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self.hist = ["forward"] * 9
        self.overrides = 0

    def __call__(self, action: str) -> str:
        last = self.hist[-1]
        new = action
        if {action, last} == {"left", "right"} or (last != "forward" and self.hist.count(last) == 9):
            new = "forward"
        if new != action:
            self.overrides += 1
        self.hist = self.hist[1:] + [new]
        return new


class FilteredBody:
    """The body behind the published action filter: each discrete action passes `filt` first."""

    def __init__(self, body: SimBody, filt: PublishedActionFilter) -> None:
        self.body, self.filt, self.motor = body, filt, body.motor

    def reset(self, x: float, y: float, yaw: float, episode: str = "", trial: int = 1) -> None:
        self.body.reset(x, y, yaw, episode, trial)

    def step(self, command: Command | None) -> None:
        if command is not None and command.action is not None:
            command = replace(command, action=self.filt(command.action))
        self.body.step(command)

    def sense(self):
        return self.body.sense()

    def truth(self):
        return self.body.truth()


def _mapped_agent(mapping: str) -> Callable[[AgentSettings], Agent]:
    """An agent factory for the in-process link: the research hook on the PN mapping."""
    def make(settings: AgentSettings) -> Agent:
        agent = Agent(settings)
        if mapping != "squared":
            agent._vision = _MappedVision(mapping)  # research hook; the default path is untouched
        return agent
    return make


def _two_cycle(steps: list, goal, events_before: int | None = None) -> bool:
    """The frames so far end in a 2-cycle: same pose as 2 and 4 frames ago, another pose between,
    turning towards the goal (mode "goal") for 5 frames, no learning in the last 4 (or, with
    `events_before` None, whatever learning)."""
    if len(steps) < 5:
        return False
    poses = [(round(f.x, 4), round(f.y, 4), round(f.heading, 4), o.mode) for f, o in steps[-5:]]
    if not (poses[-1][:3] == poses[-3][:3] == poses[-5][:3] and poses[-1][:3] != poses[-2][:3]
            and all(p[3] == "goal" for p in poses)):
        return False
    return events_before is None or events_before < len(steps) - 1 - 4


def run_episode(scene, start, goal, geodesic, robot: str, settings: AgentSettings, mapping: str,
                trials: int, frames: int = 500, size: int = 64, action_filter: bool = False) -> list[dict]:
    """Trials of one episode on the one trial loop; a trial that falls into a 2-cycle (discrete,
    no low-pass, no filter) is stopped there (deterministic: the rest repeats those two frames)."""
    steps: list = []  # (frame, model output) of the running trial, from the in-process link
    out = []
    next_seq = 0
    body = SimBody(scene, SimBodySettings(motor=robot, camera=CameraSettings(size, size), world=WorldSettings(renderer="tiny")))
    with InprocLink(InprocSettings(agent=settings), make_agent=_mapped_agent(mapping),
                    on_step=lambda f, o: steps.append((f, o))) as link:
        link.control(EpisodeStart(episode_id="investigation", goal=goal, success_radius=0.2, max_frames=frames,
                                  motor=robot))  # type: ignore[arg-type]
        detect = settings.phi_lowpass is None and not action_filter and sim_motor(robot).mode == DISCRETE_MODE
        for trial in range(1, trials + 1):
            filt = PublishedActionFilter() if action_filter else None
            steps.clear()
            cycle: dict = {}

            def stuck() -> bool:
                events = [i for i, (_, o) in enumerate(steps) if o.learned != (0, 0)]
                if not (detect and _two_cycle(steps, goal, events[-1] if events else -10**9)):
                    return False
                n = len(steps) - 1
                f, o = steps[-1]
                f2, o2 = steps[-2]
                last = events[-1] if events else None
                lf = steps[last][0] if last is not None else None
                cycle.update({"frame": n, "xy": (round(f.x, 4), round(f.y, 4)), "headings_deg": sorted(
                    {round(math.degrees(round(f.heading, 4))), round(math.degrees(round(f2.heading, 4)))}),
                    "phi_deg": [round(math.degrees(o2.phi), 1), round(math.degrees(o.phi), 1)],
                    "goal_dir_deg": round(math.degrees(math.atan2(goal[1] - f.y, goal[0] - f.x))),
                    "last_learning": None if last is None else {
                        "frames_before": n - last,
                        "distance_m": round(math.hypot(f.x - lf.x, f.y - lf.y), 3),
                        "dans": list(steps[last][1].learned), "mode": steps[last][1].mode}})
                return True

            spec = TrialSpec(episode_id="investigation", trial=trial, start=start, goal=goal, success_radius=0.2,
                             max_frames=frames, success_rule="centre_within", geodesic_length=geodesic)
            record = run_trial(link, FilteredBody(body, filt) if filt else body, spec, first_seq=next_seq,
                               should_stop=stuck)
            next_seq = record.next_seq
            success = record.outcome == "success"
            last_x, last_y = record.path[-1]
            # frames as this script always counted them: the frame index the trial ended at, + 1
            counted = frames if (cycle or record.frames >= frames) else record.frames + 1
            out.append({"trial": trial, "success": success, "spl": record.spl, "path": record.path_length,
                        "collisions": record.collisions, "frames": counted,
                        "stuck_2cycle": bool(cycle), "cycle": cycle or None,
                        "filter_overrides": None if filt is None else filt.overrides,
                        "views_left": record.consolidation["views_learned_left"],
                        "views_right": record.consolidation["views_learned_right"],
                        "final_dist": math.hypot(last_x - goal[0], last_y - goal[1])})
    body.close()
    return out


def episode_list(n: int) -> list[dict]:
    eps = [{"id": "obstacle_between", "scene": "obstacle_between"}]
    std = standard_dataset("discrete")
    picks = np.linspace(0, len(std) - 1, n).round().astype(int) if n > 0 else []
    for i in picks:
        e = std[int(i)]
        eps.append({"id": e.episode_id, "scene": e.scene_id, "start": [*e.start_xy, e.start_yaw],
                    "goal": list(e.goal_xy), "geodesic": e.geodesic_length})
    return eps


CONFIGS = {  # name: (mapping, AgentSettings overrides, published action filter)
    "A2": ("squared", {"variant": "A2"}),
    "A2+action_filter": ("squared", {"variant": "A2"}, True),
    "full:squared": ("squared", {}),
    "full:abs": ("abs", {}),
    "full:rank": ("rank", {}),
    "full:topq": ("topq", {}),
    "full:squared+lowpass": ("squared", {"phi_lowpass": 0.95}),
    "full:squared+published_escape": ("squared", {"escape_shape": "tangent"}),
    "full:published": ("published", {}),
    "full:squared+action_filter": ("squared", {}, True),
    "full:squared+lowpass+action_filter": ("squared", {"phi_lowpass": 0.95}, True),
    "full:rank+action_filter": ("rank", {}, True),
    "full:published+lowpass+action_filter": ("published", {"phi_lowpass": 0.95}, True),
}


def closed_loop(out: Path, n_episodes: int, configs: list[str], trials: int, limit: int | None = None) -> None:
    out.mkdir(parents=True, exist_ok=True)
    path = out / "closed_loop.jsonl"
    done = set()
    if path.exists():
        for line in path.read_text().splitlines():
            r = json.loads(line)
            done.add((r["episode"], r["config"]))
    for ep in episode_list(n_episodes)[:limit]:
        if ep["scene"] == "obstacle_between":
            scene = designed_scene("obstacle_between")
            start = tuple(scene.metadata["start"]); goal = tuple(scene.metadata["goal"])
            from simhost.world.geodesic import geodesic_length
            geo = geodesic_length(sim_motor("discrete").grid(scene), start[:2], goal)
        else:
            scene = load_scene(ep["scene"]); start = tuple(ep["start"]); goal = tuple(ep["goal"])
            geo = ep["geodesic"]
        for name in configs:
            if (ep["id"], name) in done:
                continue
            mapping, over, *filt = CONFIGS[name]
            settings = AgentSettings(**over)
            t0 = time.time()
            res = run_episode(scene, start, goal, geo, "discrete", settings, mapping,
                              1 if settings.variant != "full" else trials,
                              action_filter=bool(filt and filt[0]))
            rec = {"episode": ep["id"], "config": name, "geodesic": geo, "trials": res,
                   "seconds": round(time.time() - t0, 1)}
            with path.open("a") as f:
                f.write(json.dumps(rec) + "\n")
            print(ep["id"], name, [(r["success"], r["collisions"], r["stuck_2cycle"]) for r in res],
                  rec["seconds"], "s", flush=True)


# ------------------------------------------------------------------ figures
def figures(out: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    vj = out / "views.json"
    if vj.exists():
        data = json.loads(vj.read_text())
        fig, axes = plt.subplots(2, 3, figsize=(13, 7))
        for row, robot in enumerate(("discrete", "velocity")):
            res = data.get(robot, {})
            for mapping, r in res.items():
                rot = np.array(r["rotation"]); axes[row, 0].plot(rot[:, 0], rot[:, 1], "o-", label=mapping)
                tr = np.array([t for t in r["translation"] if t[1] is not None], float)
                axes[row, 1].plot(tr[:, 0], tr[:, 1], "o-", label=mapping)
                nv = np.array(r["novelty"]); axes[row, 2].plot(nv[:, 0], nv[:, 1], "o-", label=mapping)
            if res:
                nv = np.array(next(iter(res.values()))["novelty"])
                axes[row, 2].plot(nv[:, 0], nv[:, 4], "k--", label="independent codes")
            axes[row, 0].set(title=f"{robot}: winner overlap vs rotation", xlabel="rotation [deg]", ylabel="shared winners / k")
            axes[row, 1].set(title=f"{robot}: overlap vs forward translation", xlabel="translation [m]", ylabel="shared winners / k")
            axes[row, 2].set(title=f"{robot}: novel-view z after m learnt views", xlabel="m", ylabel="mean z", xscale="log")
            for a in axes[row]:
                a.grid(alpha=0.3)
            axes[row, 0].legend(fontsize=8)
        fig.tight_layout(); fig.savefig(out.parent / "investigation_views.png", dpi=110); plt.close(fig)
        fig, axes = plt.subplots(1, 2, figsize=(10, 4))
        for ax, robot in zip(axes, ("discrete", "velocity")):
            for mapping, r in data.get(robot, {}).items():
                w = np.array(r["fan_in"]["win_rate_by_fanin"])
                ax.semilogy(w[:, 0], w[:, 2], "o-", label=mapping)
            ax.axhline(0.01, color="k", ls="--", label="k/N (no bias)")
            ax.set(title=f"{robot}: P(KC wins) vs fan-in", xlabel="PN inputs of the KC", ylabel="win rate per view")
            ax.grid(alpha=0.3); ax.legend(fontsize=8)
        fig.tight_layout(); fig.savefig(out.parent / "investigation_fanin.png", dpi=110); plt.close(fig)
    cj = out / "closed_loop.jsonl"
    if cj.exists():
        recs = [json.loads(l) for l in cj.read_text().splitlines()]
        names = [c for c in CONFIGS if any(r["config"] == c for r in recs)]
        eps = sorted({r["episode"] for r in recs})
        fig, ax = plt.subplots(figsize=(10, 4))
        for j, name in enumerate(names):
            sr = [np.mean([t["success"] for t in r["trials"]]) for r in recs if r["config"] == name]
            ax.bar(j, np.mean(sr), color="C%d" % j)
            st = [np.mean([t["stuck_2cycle"] for t in r["trials"]]) for r in recs if r["config"] == name]
            ax.plot(j, np.mean(st), "kx", ms=10)
        ax.set_xticks(range(len(names))); ax.set_xticklabels(names, rotation=20, fontsize=8)
        ax.set(ylabel="SR over trials (bars); 2-cycle rate (x)", title=f"closed loop, {len(eps)} episodes, discrete robot")
        fig.tight_layout(); fig.savefig(out.parent / "investigation_closed.png", dpi=110); plt.close(fig)


# ------------------------------------------------------------------ anatomy of one 2-cycle
def probe_cycle(out: Path, trial_max: int = 3) -> dict:
    """Run the full model (defaults) on obstacle_between until its first 2-cycle; at that
    place sweep the 36 headings of the robot's 10° grid and record z_L, z_R, φ and
    g = wrap(θ* − σ + φ) (the motor turns left if g ≥ 10°, right if g ≤ −10°), with the MBON
    weights of that moment (before the trial's consolidation). On the one trial loop, a trial
    that reaches the goal ends there (no cycle can happen at the goal) and a trial without a
    cycle is consolidated with its real outcome; the committed probe's cycle is in trial 1, where
    neither applies."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    scene = designed_scene("obstacle_between")
    start = tuple(scene.metadata["start"]); goal = tuple(scene.metadata["goal"])
    body = SimBody(scene, SimBodySettings(motor="discrete", camera=CameraSettings(64, 64), world=WorldSettings(renderer="tiny")))
    steps: list = []
    found = None
    snapshot: dict = {}
    with InprocLink(on_step=lambda f, o: steps.append((f, o))) as link:
        link.control(EpisodeStart(episode_id="probe", goal=goal, success_radius=0.2, max_frames=500,
                                  motor="discrete"))
        agent = link.session.agent
        mb = agent.mushroom_body
        next_seq = 0
        for trial in range(1, trial_max + 1):
            steps.clear()

            def cycling() -> bool:
                if not _two_cycle(steps, goal):
                    return False
                f = steps[-1][0]
                snapshot.update(found=(trial, len(steps) - 1, f.x, f.y, f.heading), w=mb.w.copy())  # before consolidation
                return True

            record = run_trial(link, body, TrialSpec(episode_id="probe", trial=trial, start=start, goal=goal,
                                                     max_frames=500, success_rule="centre_within"),
                               first_seq=next_seq, should_stop=cycling)
            next_seq = record.next_seq
            if snapshot:
                found = snapshot["found"]
                break
    if not found:
        return {}
    trial, n, x, y, h = found
    theta = math.atan2(goal[1] - y, goal[0] - x)
    rows = []
    w = np.empty(mb.k, np.int32)
    for i in range(36):
        sig = h + math.radians(10 * (i - 18))
        body.reset(x, y, sig)
        img = body.sense().image
        mb.code(agent.vision(img), w)
        zl, zr = float(snapshot["w"][0, w].sum() / mb.k), float(snapshot["w"][1, w].sum() / mb.k)
        phi = 180 * (zl - zr)
        g = (math.degrees(theta - sig) + phi + 180) % 360 - 180
        rows.append([round(math.degrees(sig - h)), zl, zr, phi, g])
    body.close()
    r = np.array(rows)
    fig, ax = plt.subplots(figsize=(8, 4))
    rel_goal = (math.degrees(theta - h) + 180) % 360 - 180
    ax.plot(r[:, 0], r[:, 3], "o-", label="φ [deg]")
    ax.plot(r[:, 0], r[:, 4], "s-", label="g = θ* − σ + φ [deg]")
    ax.plot(r[:, 0], ((rel_goal - r[:, 0]) + 180) % 360 - 180, "k:", label="θ* − σ (no MB)")
    ax.axhspan(-10, 10, color="g", alpha=0.15, label="forward band |g| < 10°")
    ax.axvline(0, color="r", lw=0.8); ax.axvline(10, color="r", lw=0.8)
    ax.set(xlabel="heading relative to the cycle's lower heading [deg]", ylabel="deg", ylim=(-190, 190),
           title=f"obstacle_between, trial {trial}, frame {n}: the 2-cycle (red lines)")
    ax.grid(alpha=0.3); ax.legend(fontsize=8)
    fig.tight_layout(); fig.savefig(out.parent / "investigation_cycle.png", dpi=110); plt.close(fig)
    res = {"trial": trial, "frame": n, "xy": [x, y], "heading_deg": math.degrees(h), "goal_rel_deg": rel_goal,
           "sweep": rows}
    write_json(out / "cycle_probe.json", res)
    return res


# ------------------------------------------------------------------ tables
def tables(out: Path) -> str:
    """Markdown tables of everything measured (printed by ``tables``)."""
    lines = []
    for name in ("views.json", "views_256px.json"):
        vj = out / name
        if not vj.exists():
            continue
        data = json.loads(vj.read_text())
        for robot, res in data.items():
            lines.append(f"\n### {name} — {robot} camera\n")
            rot_cols = [10, 20, 30, 60, 90]
            lines.append("| mapping | mean x | " + " | ".join(f"rot {d}°" for d in rot_cols)
                         + " | trans 0.1 m | 0.25 m | 0.5 m | 1 m | unrelated (same scene) | unrelated (other scene) |")
            lines.append("|---" * (2 + len(rot_cols) + 6) + "|")
            for mapping, r in res.items():
                rot = {round(a): m for a, m, *_ in r["rotation"]}
                tr = {t[0]: t[1] for t in r["translation"]}
                f = lambda v: "–" if v is None else f"{v:.2f}"
                lines.append(f"| {mapping} | {r['sparsity_mean_x']:.2f} | " + " | ".join(f(rot.get(d)) for d in rot_cols)
                             + f" | {f(tr.get(0.1))} | {f(tr.get(0.25))} | {f(tr.get(0.5))} | {f(tr.get(1.0))} | "
                             f"{f(r['unrelated_same_scene'][0])} | {f(r['unrelated_other_scene'][0])} |")
            lines.append("\n| mapping | z m=1 | m=4 | m=16 | m=100 | min z m=4 | z(10° from a learnt view) m=4 | independent codes m=4 / m=100 |")
            lines.append("|---|---|---|---|---|---|---|---|")
            for mapping, r in res.items():
                nv = {row[0]: row for row in r["novelty"]}
                lines.append(f"| {mapping} | {nv[1][1]:.3f} | {nv[4][1]:.3f} | {nv[16][1]:.3f} | {nv[100][1]:.3f} | "
                             f"{nv[4][3]:.3f} | {nv[4][5]:.3f} | {nv[4][4]:.3f} / {nv[100][4]:.3f} |")
            lines.append("\n| mapping | mean fan-in of winners (all KCs: 10.0) | winners from top-1 % fan-in KCs | KCs winning in > 50 % of views | their share of all wins | distinct KCs ever winning |")
            lines.append("|---|---|---|---|---|---|")
            for mapping, r in res.items():
                fi = r["fan_in"]
                lines.append(f"| {mapping} | {fi['mean_fan_in_winners']:.1f} | {fi['share_winners_in_top1pct_fanin']:.2f} | "
                             f"{fi['kcs_winning_in_over_half_of_views']} | {fi['share_of_winners_from_those']:.2f} | "
                             f"{fi['distinct_kcs_ever_winning']} / {fi['n_views']} views |")
            lines.append("\n| mapping | memory | adjacent pairs with \\|Δφ\\| ≥ 10° | median max jump [°] | goal directions with a 2-cycle | positions with one |")
            lines.append("|---|---|---|---|---|---|")
            for mapping, r in res.items():
                for sc, t in r["traps"].items():
                    lines.append(f"| {mapping} | {sc} | {t['pairs_jump_ge_10deg']:.2f} | {t['max_jump_median_deg']:.0f} | "
                                 f"{t['trap_fraction_mean']:.2f} | {t['positions_with_trap']:.2f} |")
    cj = out / "closed_loop.jsonl"
    if cj.exists():
        recs = [json.loads(l) for l in cj.read_text().splitlines()]
        eps = sorted({r["episode"] for r in recs}, key=lambda e: (e != "obstacle_between", e))
        names = [c for c in CONFIGS if any(r["config"] == c for r in recs)]
        lines.append(f"\n### closed loop, discrete robot, {len(eps)} episodes (full: 5 trials each)\n")
        lines.append("| config | episodes | SR (all trials) | SR trial 1 | SR trial 5 | SPL | collisions / trial | trials ending in a 2-cycle | episodes with ≥ 1 success |")
        lines.append("|---|---|---|---|---|---|---|---|---|")
        for name in names:
            rs = [r for r in recs if r["config"] == name]
            ts = [t for r in rs for t in r["trials"]]
            t1 = [r["trials"][0]["success"] for r in rs]
            t5 = [r["trials"][-1]["success"] for r in rs]
            lines.append(f"| {name} | {len(rs)} | {np.mean([t['success'] for t in ts]):.2f} | {np.mean(t1):.2f} | "
                         f"{np.mean(t5):.2f} | {np.mean([t['spl'] for t in ts]):.2f} | "
                         f"{np.mean([t['collisions'] for t in ts]):.1f} | {np.mean([t['stuck_2cycle'] for t in ts]):.2f} | "
                         f"{sum(any(t['success'] for t in r['trials']) for r in rs)} |")
        lines.append("\nPer episode (successes out of trials; c = trials ending in a 2-cycle):\n")
        lines.append("| episode | " + " | ".join(names) + " |")
        lines.append("|---" * (len(names) + 1) + "|")
        for e in eps:
            row = []
            for name in names:
                r = next((r for r in recs if r["config"] == name and r["episode"] == e), None)
                if r is None:
                    row.append("")
                    continue
                n_s = sum(t["success"] for t in r["trials"]); n_c = sum(t["stuck_2cycle"] for t in r["trials"])
                row.append(f"{n_s}/{len(r['trials'])}" + (f" c{n_c}" if n_c else ""))
            lines.append(f"| {e} | " + " | ".join(row) + " |")
        cyc = [t["cycle"] for r in recs for t in r["trials"] if t.get("cycle")]
        if cyc:
            ll = [c["last_learning"] for c in cyc if c["last_learning"]]
            lines.append(f"\n2-cycles: {len(cyc)}; {sum(c['last_learning'] is None for c in cyc)} before any learning in "
                         f"the trial; of the others, {sum(l['distance_m'] == 0.0 for l in ll)} at exactly the place of "
                         f"the last learning event, which was an escape end (contralateral DAN) in "
                         f"{sum(l['mode'] == 'goal' for l in ll)} and a collision in {sum(l['mode'] == 'escape' for l in ll)}; "
                         f"median φ jump at the cycle {np.median([abs(c['phi_deg'][0] - c['phi_deg'][1]) for c in cyc]):.0f}°.")
    text = "\n".join(lines)
    return text


# ------------------------------------------------------------------ CLI
def main(argv: list[str] | None = None) -> int:
    ap = OneLineParser(prog="python docs/investigation/investigate.py", description=__doc__,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    v = sub.add_parser("views"); v.add_argument("--out", type=Path, required=True)
    v.add_argument("--positions", type=int, default=6, help="positions per scene")
    v.add_argument("--scenes", default="obstacle_between,val_00,val_03,val_06,val_09,val_12")
    v.add_argument("--mappings", default=",".join(MAPPINGS))
    v.add_argument("--robots", default="discrete,velocity")
    v.add_argument("--size", type=int, default=64, help="camera side [px]")
    c = sub.add_parser("closed"); c.add_argument("--out", type=Path, required=True)
    c.add_argument("--episodes", type=int, default=10, help="standard discrete episodes (plus obstacle_between)")
    c.add_argument("--configs", default=",".join(CONFIGS))
    c.add_argument("--trials", type=int, default=5)
    c.add_argument("--limit", type=int, default=None, help="only the first N episodes of the list")
    f = sub.add_parser("figures"); f.add_argument("--out", type=Path, required=True)
    t = sub.add_parser("tables"); t.add_argument("--out", type=Path, required=True)
    pc = sub.add_parser("probe"); pc.add_argument("--out", type=Path, required=True)
    a = ap.parse_args(argv)
    if a.cmd == "views":
        a.out.mkdir(parents=True, exist_ok=True)
        name = "views.json" if a.size == 64 else f"views_{a.size}px.json"
        res = json.loads((a.out / name).read_text()) if (a.out / name).exists() else {}
        for robot in a.robots.split(","):
            t0 = time.time()
            views = sample_views(robot, a.scenes.split(","), a.positions, seed=1, size=a.size)
            check_squared_matches_vision(views["positions"][0]["rot"][0])
            print(robot, "rendered", len(views["positions"]), "positions in", round(time.time() - t0), "s", flush=True)
            res.setdefault(robot, {})
            for mapping in a.mappings.split(","):
                t0 = time.time()
                res[robot][mapping] = measure_views(views, mapping)
                print(robot, mapping, round(time.time() - t0), "s", json.dumps(
                    {k: res[robot][mapping][k] for k in ("unrelated_same_scene", "traps")}), flush=True)
                write_json(a.out / name, res)
        figures(a.out)
    elif a.cmd == "closed":
        closed_loop(a.out, a.episodes, a.configs.split(","), a.trials, a.limit)
        figures(a.out)
    elif a.cmd == "probe":
        r = probe_cycle(a.out)
        for row in r.get("sweep", []):
            print(row[0], "zL=%.3f zR=%.3f phi=%.1f g=%.1f" % tuple(row[1:]))
    elif a.cmd == "tables":
        print(tables(a.out))
    else:
        figures(a.out)
    return 0


if __name__ == "__main__":
    sys.exit(run_main("docs/investigation/investigate.py", main))
