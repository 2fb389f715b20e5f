"""`simhost report` pieces that need no run: the full-set estimate of a subset, a dataset path
recorded in another checkout; and the committed page regenerated from the committed results."""

from __future__ import annotations

from pathlib import Path

import pytest

from simhost.experiments.results_report import _full_set_estimate, _project_relative


def test_full_set_estimate_scales_each_robots_mean_episode_by_the_runs_rate() -> None:
    lines = [  # discrete: episodes of 1000 and 3000 frames (two trial lines in one); velocity: one of 500
        {"motor": "discrete", "key": "discrete/a", "frames": 600}, {"motor": "discrete", "key": "discrete/a", "frames": 400},
        {"motor": "discrete", "key": "discrete/b", "frames": 3000},
        {"motor": "velocity", "key": "velocity/a", "frames": 500},
    ]
    sessions = [{"wall_s": 9.0, "frames": 3000}, {"wall_s": 1.0, "frames": 1500}]  # 450 frames/s
    text = _full_set_estimate(lines, sessions, per_robot=105)
    # 105 × 2000 + 105 × 500 = 262 500 frames at 450 frames/s = 583 s = 9.7 min (the overall mean
    # episode, 1500 frames, would give 11.7 min)
    assert "at this rate: 10 min" in text and "(0.26 M frames" in text and "discrete 2000, velocity 500" in text
    assert _full_set_estimate(lines, [], per_robot=105) == ""


def test_a_dataset_recorded_in_another_checkout_is_named_relative_to_this_one(tmp_path: Path) -> None:
    (tmp_path / "simhost" / "data").mkdir(parents=True)
    (tmp_path / "simhost" / "data" / "set.json").write_text("{}")
    assert _project_relative("/elsewhere/mbcx/simhost/data/set.json", root=tmp_path) == "simhost/data/set.json"
    assert _project_relative(str(tmp_path / "simhost" / "data" / "set.json"), root=tmp_path) == "simhost/data/set.json"
    assert _project_relative("/elsewhere/other.json", root=tmp_path) == "/elsewhere/other.json"


@pytest.mark.slow
def test_the_committed_results_regenerate_the_report(tmp_path) -> None:
    """docs/results.md is made from docs/results-data/ (README); the report code must keep reading it."""
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[3]
    data = root / "docs" / "results-data"
    out = tmp_path / "results.md"
    conformance, velocity = data / "conformance", data / "conformance_velocity"
    done = subprocess.run(
        [sys.executable, "-m", "simhost", "--log-level", "WARNING", "report",
         "--bench", str(data / "bench_velocity_house"), "--bench", str(data / "bench_velocity_random_published"),
         "--bench", str(data / "bench_gl"), "--bench", str(data / "bench_gl_256"),
         "--bench", str(data / "bench"), "--bench", str(data / "bench_velocity_random"),
         "--sweep", str(data / "sweep_a2solved_published_gl"), "--sweep", str(data / "sweep_published_gl"),
         "--sweep", str(data / "sweep_a2solved_published"), "--sweep", str(data / "sweep_house"),
         "--sweep", str(data / "sweep_published"),
         "--sweep", str(data / "sweep"), "--sweep", str(data / "sweep_a2solved"),
         "--conformance", str(conformance / "published_256_seeds012345"),
         "--conformance", str(conformance / "published_64gl_seeds012345"),
         "--conformance", str(conformance / "published_seeds012"), str(conformance / "published_seeds345"),
         "--conformance", str(conformance / "mbcx_256_seeds012345"),
         "--conformance", str(conformance / "mbcx_64gl_seeds012345"),
         "--conformance", str(conformance / "mbcx_seeds012"), str(conformance / "mbcx_seeds345"),
         "--conformance", str(velocity / "published_256_seeds012345"),
         "--conformance", str(velocity / "published_64gl_seeds012345"),
         "--conformance", str(velocity / "published_seeds01"),
         "--findings", str(root / "docs" / "findings.md"), "--out", str(out)],
        cwd=root, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    report = out.read_text()
    for text in ("discrete robot: 105 episodes", "velocity robot: 105 episodes", "published profile",
                 "episode `rnd_val_10-005`", "episode `rnd_val_05-005`", "sweep_a2solved_fig5_sweep.png",
                 "episode `rnd_house_04-001`",
                 "episodes `val_velocity_random.json`", "episodes `val_velocity_house.json`",
                 "velocity robot: 105 episodes, 87 hard", "velocity robot: 105 episodes, 103 hard", "## What we found",
                 "bench_velocity_random_fig3_variants.png", "## The full model against the authors' own agents",
                 "full, mean (min–max) of 6 seeds", "The velocity full model by trial", "mbcx profile",
                 "`pn_mapping` = `\"squared\"`",
                 "256 px frames (gl camera)", "64 px frames (gl camera)", "64 × 64 px frames", "256 × 256 px frames",
                 "Dataset: simhost/data/val_velocity_house.json",
                 "the OL run's first trials on all 105 episodes", "by construction, not a finding"):
        assert text in report, text
    # Each robot table leads with what is not picked by outcome: A1, A2 and the 20 trials.
    assert report.count("**Not picked by outcome**") == 9
    assert report.count("| | A1 | A2 | 1 (first) | 2 |") == 9 and report.count(" 20 (OL) |") == 9
    assert report.count("The first trial against A2, paired over the 105 episodes.") == 9
    # Our figures are the committed report's. Compare variant, SR, SPL and collisions of every
    # table row (the paper's columns come from simhost/data/paper_results.json).
    def our_columns(text: str) -> list[list[str]]:
        rows = [line.split("|")[1:5] for line in text.splitlines()
                if line.startswith("| ") and line.split("|")[1].strip() in ("A1", "A2", "first", "learnt", "CP", "OL")]
        return [[cell.strip() for cell in row] for row in rows]

    committed = our_columns((root / "docs" / "results.md").read_text())
    assert len(committed) == 9 * 6  # nine robot tables (six benches)
    assert our_columns(report) == committed
