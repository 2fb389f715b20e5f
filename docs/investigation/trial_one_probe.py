"""Trial 1 of A2 and of the full model on one velocity-robot episode, in process (the one trial
loop, `simhost.task.trial.run_trial`, over the in-process link, as investigate.py): where do they
part, and what does the MB do after?

    python docs/investigation/trial_one_probe.py val_08-000 --out docs/figures/investigation

Prints the frame of the first learning event, of the first |φ| ≥ 1°, of the first pose
difference, the collisions and learning events of both, and writes every frame of both to
`<out>/trial_one_<episode>.json`.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from protocol.helpers.atomic_files import write_json
from protocol.messages import EpisodeStart
from simhost.task.datasets import standard_dataset
from simhost.world.camera import CameraSettings
from simhost.world.engine import WorldSettings
from simhost.task.trial import TrialSpec, run_trial
from simhost.transport.inproc import InprocLink
from simhost.world.scene_ids import load_scene
from simhost.world.sim_body import SimBody, SimBodySettings


def run(ep, variant: str, frames: int = 500) -> tuple[list[dict], bool]:
    """One trial from fresh memory; every frame's pose, collision, mode, φ, z, DANs and command
    (the frame as the controller received it, the model's output for it)."""
    rec: list[dict] = []

    def on_step(f, o) -> None:
        rec.append({"n": f.seq, "x": round(f.x, 3), "y": round(f.y, 3), "hdg": round(math.degrees(f.heading), 1),
                    "hit": bool(f.collision.hit), "mode": o.mode, "phi": round(math.degrees(o.phi), 1),
                    "zl": round(o.z_left, 3), "zr": round(o.z_right, 3), "learned": list(o.learned),
                    "v": round(o.linear, 3), "w": round(o.angular, 3)})

    spec = TrialSpec(episode_id=ep.episode_id, trial=1, start=(*ep.start_xy, ep.start_yaw), goal=ep.goal_xy,
                     success_radius=ep.success_radius, max_frames=frames, success_rule="centre_within",
                     geodesic_length=ep.geodesic_length)
    with SimBody(load_scene(ep.scene_id), SimBodySettings(motor="velocity", camera=CameraSettings(64, 64), world=WorldSettings(renderer="tiny"))) as body, \
            InprocLink(on_step=on_step) as link:
        link.control(EpisodeStart(episode_id=ep.episode_id, goal=ep.goal_xy, success_radius=ep.success_radius,
                                  max_frames=frames, motor="velocity", agent={"variant": variant}))
        record = run_trial(link, body, spec)
    return rec, record.outcome == "success"


parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
parser.add_argument("episode", nargs="?", default="val_08-000", help="episode_id of the velocity validation set")
parser.add_argument("--out", type=Path, default=Path("docs/figures/investigation"))
args = parser.parse_args()
ep_id = args.episode
ep = next((e for e in standard_dataset("velocity") if e.episode_id == ep_id), None)
if ep is None:
    raise SystemExit(f"no episode {ep_id!r} in the velocity validation set")
a2, ok2 = run(ep, "A2")
full, okf = run(ep, "full")
print("A2 success", ok2, len(a2), "frames; full success", okf, len(full), "frames")
div = next((i for i, (a, b) in enumerate(zip(a2, full)) if (a["x"], a["y"], a["hdg"]) != (b["x"], b["y"], b["hdg"])), None)
first_learn = next((r["n"] for r in full if r["learned"] != [0, 0]), None)
first_phi = next((r["n"] for r in full if abs(r["phi"]) >= 1.0), None)
print("first pose divergence frame", div, "first learning frame", first_learn, "first |phi|>=1deg frame", first_phi)
learn = [(r["n"], r["learned"], r["mode"], r["x"], r["y"]) for r in full if r["learned"] != [0, 0]]
print("learning events (frame, DANs, mode, x, y):", learn[:12], "... total", len(learn))
hits = [r["n"] for r in full if r["hit"]]
hits2 = [r["n"] for r in a2 if r["hit"]]
print("full collisions", len(hits), hits[:15])
print("A2 collisions", len(hits2), hits2[:15])
big = [(r["n"], r["phi"], r["mode"], r["x"], r["y"]) for r in full if abs(r["phi"]) >= 20]
print("frames with |phi| >= 20 deg:", len(big), big[:10])
print("escape frames: full", sum(r["mode"] == "escape" for r in full), "of", len(full),
      "; A2", sum(r["mode"] == "escape" for r in a2), "of", len(a2))
args.out.mkdir(parents=True, exist_ok=True)
write_json(args.out / f"trial_one_{ep_id}.json", {"episode": ep_id, "A2": a2, "full": full}, indent=None)
