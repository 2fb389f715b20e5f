"""Do the committed results still come out of the code? (`python -m simhost recheck`)

For a committed results directory (docs/results-data), rerun a sample of its jobs with the command
that made it and compare the new trial lines with the committed ones, every field but the
wall-clock ones, after the field migration (`migration.py`) of the committed lines.

How: the committed lines of every other job are copied into a fresh `--out` directory and the
command runs there; it resumes, so it runs only the sampled jobs, in the way it ran them all (the
same job builder, the same workers). The sample is the `n` cheapest jobs (fewest frames in the
committed lines; ties by key), so a check costs seconds to minutes, not the run's hours.

`COMMANDS` holds each directory's command as the README gives it. Directories written by earlier
versions of the model's rules (before the published profile took the authors' PN mappings, or
without a renderer) are not listed: their lines came from rules that are no longer any profile's.
"""

from __future__ import annotations

import json
import subprocess
import sys
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

from protocol.helpers.atomic_files import write_text
from simhost.experiments.migration import migrate_line

WALL_CLOCK = frozenset({"wall_s"})  # [s] fields that measure the machine, not the model
# Directories whose lines carry a label of the day they were made that names those rules otherwise
# than today (their run.json's note says how): the label is left out of the comparison, the results are not.
RELABELLED: dict[str, frozenset[str]] = {
    "conformance/mbcx_seeds345": frozenset({"profile"}),  # "published" of that day = mbcx now
    "conformance/published_seeds345": frozenset({"overrides"}),  # pn_mapping given, = the profile's now
    "conformance_velocity/published_seeds01": frozenset({"task"}),  # made before lines named their task
}

_GL64 = ("--renderer", "gl", "--size", "64")
_TINY64 = ("--renderer", "tiny", "--size", "64")
_SEEDS6 = ("--seeds", "0", "1", "2", "3", "4", "5")

# directory (under docs/results-data) -> the command (after `python -m simhost`) that wrote it
COMMANDS: dict[str, tuple[str, ...]] = {
    "bench_gl": ("bench", *_GL64),
    "bench_gl_256": ("bench", "--renderer", "gl", "--size", "256"),
    "bench_velocity_house": ("bench", *_GL64, "--motor", "velocity",
                             "--episodes", "simhost/data/val_velocity_house.json"),
    "bench_velocity_random_published": ("bench", *_GL64, "--motor", "velocity",
                                        "--episodes", "simhost/data/val_velocity_random.json"),
    "first_trial_256/velocity_house": ("bench", "--renderer", "gl", "--size", "256", "--motor", "velocity",
                                       "--episodes", "simhost/data/val_velocity_house.json", "--trials", "1"),
    "first_trial_256/velocity_random": ("bench", "--renderer", "gl", "--size", "256", "--motor", "velocity",
                                        "--episodes", "simhost/data/val_velocity_random.json", "--trials", "1"),
    "sweep_a2solved_published_gl": ("sweep", *_GL64, "--episode", "rnd_val_05-005"),
    "sweep_published_gl": ("sweep", *_GL64),
    "sweep_a2solved_published": ("sweep", *_TINY64, "--episode", "rnd_val_05-005"),
    "sweep_published": ("sweep", *_TINY64),
    "sweep_house": ("sweep", *_GL64, "--dataset", "velocity_house",
                    "--a2-solved-from", "docs/results-data/bench_velocity_house"),
    "conformance/published_seeds012": ("conformance", *_TINY64, "--seeds", "0", "1", "2"),
    "conformance/published_seeds345": ("conformance", *_TINY64, "--seeds", "3", "4", "5"),
    "conformance/mbcx_seeds012": ("conformance", *_TINY64, "--seeds", "0", "1", "2",
                                  "--agent", '{"profile": "mbcx"}'),
    "conformance/mbcx_seeds345": ("conformance", *_TINY64, "--seeds", "3", "4", "5",
                                  "--agent", '{"profile": "mbcx"}'),
    "conformance/published_256_seeds012345": ("conformance", "--renderer", "gl", *_SEEDS6, "--size", "256"),
    "conformance/published_64gl_seeds012345": ("conformance", "--renderer", "gl", *_SEEDS6, "--size", "64"),
    "conformance/mbcx_256_seeds012345": ("conformance", "--renderer", "gl", *_SEEDS6, "--size", "256",
                                         "--agent", '{"profile": "mbcx"}'),
    "conformance/mbcx_64gl_seeds012345": ("conformance", "--renderer", "gl", *_SEEDS6, "--size", "64",
                                          "--agent", '{"profile": "mbcx"}'),
    "conformance_velocity/published_seeds01": ("conformance", *_TINY64, "--motor", "velocity", "--seeds", "0", "1"),
    "conformance_velocity/published_256_seeds012345": ("conformance", "--renderer", "gl", *_SEEDS6,
                                                       "--motor", "velocity", "--size", "256"),
    "conformance_velocity/published_64gl_seeds012345": ("conformance", "--renderer", "gl", *_SEEDS6,
                                                        "--motor", "velocity", "--size", "64"),
    "senses/sense_sweep_discrete": ("sense-sweep", *_GL64, "--motor", "discrete", "--per-scene", "1", "--trials", "3"),
    "senses/sense_sweep_velocity_house": ("sense-sweep", *_GL64, "--motor", "velocity", "--per-scene", "1",
                                          "--trials", "3", "--episodes", "simhost/data/val_velocity_house.json"),
    "senses/one_in_out_discrete": ("sense-sweep", *_GL64, "--cells", "table", "--motor", "discrete", "--per-scene", "3",
                                   "--trials", "3"),
    "senses/one_in_out_velocity_house": ("sense-sweep", *_GL64, "--cells", "table", "--motor", "velocity",
                                         "--per-scene", "3", "--trials", "3",
                                         "--episodes", "simhost/data/val_velocity_house.json"),
    "senses/bench_discrete_typical": ("bench", *_GL64, "--motor", "discrete", "--senses", "typical"),
    "senses/bench_velocity_house_typical": ("bench", *_GL64, "--motor", "velocity", "--senses", "typical",
                                            "--episodes", "simhost/data/val_velocity_house.json"),
}


@dataclass
class DirectoryCheck:
    """The outcome of rechecking one committed directory."""

    directory: str
    command: tuple[str, ...]
    keys: list[str]  # the jobs rerun
    lines: int = 0  # committed lines compared
    identical: int = 0  # of them, equal in every field but the wall-clock ones
    differences: list[str] = field(default_factory=list)  # "key trial variant: field committed → now"
    wall_s: float = 0.0  # [s] the command's run

    @property
    def ok(self) -> bool:
        return self.lines > 0 and self.identical == self.lines and not self.differences

    def to_dict(self) -> dict:
        return {"directory": self.directory, "command": list(self.command), "keys": self.keys,
                "lines": self.lines, "identical": self.identical, "differences": self.differences,
                "wall_s": round(self.wall_s, 1), "ok": self.ok}


def committed_lines(directory: Path) -> list[dict]:
    """The committed trial lines of `directory`, migrated to today's names."""
    run_path = directory / "run.json"
    run = json.loads(run_path.read_text()) if run_path.exists() else None  # as written (migrate_line)
    text = (directory / "trials.jsonl").read_text()
    return [migrate_line(json.loads(raw), run) for raw in text.splitlines() if raw.strip()]


def cheapest_keys(lines: list[dict], n: int) -> list[str]:
    """The `n` job keys with the fewest frames over their lines (ties: by key)."""
    frames: dict[str, int] = defaultdict(int)
    for line in lines:
        frames[line["key"]] += int(line["frames"])
    return sorted(frames, key=lambda k: (frames[k], k))[:n]


def compare(committed: list[dict], rerun: list[dict], keys: list[str],
            ignored: frozenset[str] = frozenset()) -> tuple[int, int, list[str]]:
    """(lines compared, identical, differences) of `keys`' lines: in order, per job; the wall-clock
    fields and `ignored` left out."""
    def by_key(lines: list[dict]) -> dict[str, list[dict]]:
        grouped: dict[str, list[dict]] = defaultdict(list)
        for line in lines:
            grouped[line["key"]].append(line)
        return grouped

    old, new = by_key(committed), by_key(rerun)
    compared = identical = 0
    differences: list[str] = []
    for key in keys:
        if len(old[key]) != len(new[key]):
            differences.append(f"{key}: {len(old[key])} committed lines, {len(new[key])} now")
        for a, b in zip(old[key], new[key]):
            compared += 1
            fields = sorted((set(a) | set(b)) - WALL_CLOCK - ignored)
            changed = [f for f in fields if a.get(f, "<absent>") != b.get(f, "<absent>")]
            if not changed:
                identical += 1
                continue
            where = f"{key} {a.get('variant')} trial {a.get('trial')}"
            differences += [f"{where}: {f} {a.get(f, '<absent>')!r} → {b.get(f, '<absent>')!r}" for f in changed]
    return compared, identical, differences


def recheck(root: Path, directory: str, out: Path, n: int = 1, workers: int = 1,
            python: str = sys.executable) -> DirectoryCheck:
    """Rerun the `n` cheapest jobs of `root/directory` into `out` (made afresh) and compare."""
    import time

    if directory not in COMMANDS:
        raise ValueError(f"{directory}: no command is known for it; expected one of {sorted(COMMANDS)}")
    source = root / "docs" / "results-data" / directory
    lines = committed_lines(source)
    keys = cheapest_keys(lines, n)
    out.mkdir(parents=True, exist_ok=False)
    kept = [line for line in lines if line["key"] not in keys]
    write_text(out / "trials.jsonl", "".join(json.dumps(line, sort_keys=True) + "\n" for line in kept))
    command = COMMANDS[directory]
    started = time.monotonic()
    done = subprocess.run([python, "-m", "simhost", *command, "--out", str(out), "--workers", str(workers)],
                          cwd=root, capture_output=True, text=True)
    check = DirectoryCheck(directory, command, keys, wall_s=time.monotonic() - started)
    if done.returncode not in (0,):
        tail = (done.stderr or done.stdout).strip().splitlines()[-3:]
        check.differences.append(f"the command failed (exit {done.returncode}): {' | '.join(tail)}")
        return check
    rerun = committed_lines(out)
    check.lines, check.identical, differences = compare(lines, rerun, keys, RELABELLED.get(directory, frozenset()))
    check.differences += differences
    return check
