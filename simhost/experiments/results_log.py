"""A results directory that survives interruption: what was run, what finished, what failed.

Files (all JSON lines, appended, one `write` per finished job so a job is all there or absent):

================  ==========================================================================
``run.json``      the settings of the run (frames, trials, dataset...); a rerun with other
                  settings into the same directory is refused (it would mix results)
``trials.jsonl``  one line per trial (`jobs.trial_line`); every line of a job carries
                  ``trials_in_job``, so a job whose lines were cut short by a crash is seen as
                  unfinished, dropped on load and rerun
``failures.jsonl`` one line per failed attempt: job key, attempt, reason, time
``sessions.jsonl`` one line per invocation: start, wall time, jobs and frames done, workers
``paths/``        per job, the trials' paths (JSON), for Fig. 4-like pictures
================  ==========================================================================
"""

from __future__ import annotations

import json
import logging
import os
import time
from collections import defaultdict
from pathlib import Path

from protocol.helpers.atomic_files import write_json, write_text
from protocol.helpers.cli_errors import UsageError, read_json_file, read_json_lines
from simhost.experiments.jobs import JobResult
from simhost.experiments.migration import migrate_line, migrate_run

log = logging.getLogger("simhost.experiments.results_log")
RESTART_HINT = "use another --out, or delete the directory to start again"


def _safe_name(key: str) -> str:
    return "".join(c if c.isalnum() or c in "-_.=" else "_" for c in key)


class ResultsLog:
    """`ResultsLog(out, settings)`: opens (or creates) the directory; `finished` = job keys done."""

    def __init__(self, out: Path, settings: dict) -> None:
        self.out = Path(out)
        self.out.mkdir(parents=True, exist_ok=True)
        (self.out / "paths").mkdir(exist_ok=True)
        self.trials_path = self.out / "trials.jsonl"
        self.failures_path = self.out / "failures.jsonl"
        self.sessions_path = self.out / "sessions.jsonl"
        run_path = self.out / "run.json"
        if run_path.exists():
            written = read_json_file(run_path, hint=RESTART_HINT)
            # in today's names; a field added since counts where the new settings have it
            previous = {k: v for k, v in migrate_run(written).items() if k in written or k in settings}
            if previous != settings:
                changed = sorted(k for k in set(previous) | set(settings) if previous.get(k) != settings.get(k))
                raise UsageError(
                    f"{self.out}: holds results of a run with other settings ({', '.join(changed)} differ);"
                    f" {RESTART_HINT}")
        else:
            write_json(run_path, settings, sort_keys=True)
        self.finished = self._load()

    def _load(self) -> set[str]:
        """Keys of complete jobs; lines of incomplete jobs (a crash mid-write) are dropped."""
        if not self.trials_path.exists():
            return set()
        groups: dict[str, list[str]] = defaultdict(list)
        expected: dict[str, int] = {}
        bad = 0
        for raw in self.trials_path.read_bytes().decode("utf-8", errors="replace").splitlines():
            try:
                line = json.loads(raw)
                key, n = line["key"], int(line["trials_in_job"])
            except (ValueError, KeyError, TypeError):
                bad += 1
                continue
            groups[key].append(raw)
            expected[key] = n
        complete = {k for k, g in groups.items() if len(g) == expected[k]}
        dropped = sum(len(g) for k, g in groups.items() if k not in complete)
        if bad or dropped:
            log.warning("%s: dropping %d unreadable and %d lines of unfinished jobs; those jobs rerun",
                        self.trials_path, bad, dropped)
            kept = [raw for k in groups if k in complete for raw in groups[k]]
            write_text(self.trials_path, "".join(r + "\n" for r in kept))
        return complete

    @staticmethod
    def _append(path: Path, lines: list[dict]) -> None:
        text = "".join(json.dumps(line, sort_keys=True) + "\n" for line in lines)
        with open(path, "a", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())

    def record(self, result: JobResult) -> None:
        """Append a finished job (its paths first, so a job in trials.jsonl has its paths)."""
        if result.paths is not None:
            path = self.out / "paths" / f"{_safe_name(result.key)}.json"
            write_json(path, {"key": result.key, **result.paths}, indent=None)
        self._append(self.trials_path, [{**line, "trials_in_job": len(result.lines)} for line in result.lines])
        self.finished.add(result.key)

    def fail(self, key: str, attempt: int, reason: str) -> None:
        self._append(self.failures_path, [{"key": key, "attempt": attempt, "reason": reason,
                                           "time": time.strftime("%Y-%m-%dT%H:%M:%S")}])

    def session(self, info: dict) -> None:
        self._append(self.sessions_path, [info])



def _json_lines(path: Path) -> list[dict]:
    path = Path(path)
    return read_json_lines(path) if path.exists() else []


def read_lines(path: Path) -> list[dict]:
    """Trial lines of a `trials.jsonl` in today's names (`migration.py`; complete jobs only: load it
    through ResultsLog first)."""
    path = Path(path)
    run_path = path.parent / "run.json"
    run = read_json_file(run_path) if run_path.exists() else None
    return [migrate_line(line, run) for line in _json_lines(path)]


def read_run(out: Path) -> dict:
    """A results directory's run.json in today's names (FileNotFoundError when it has none)."""
    return migrate_run(read_json_file(Path(out) / "run.json"))


def read_sessions(out: Path) -> list[dict]:
    return _json_lines(Path(out) / "sessions.jsonl")


def read_failures(out: Path) -> list[dict]:
    return _json_lines(Path(out) / "failures.jsonl")


def read_paths(out: Path, key: str) -> dict | None:
    """The stored paths of a job (`jobs.JobResult.paths`) in today's names, or None."""
    path = Path(out) / "paths" / f"{_safe_name(key)}.json"
    return migrate_line(read_json_file(path)) if path.exists() else None
