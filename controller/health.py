"""The controller process's health, for long runs (`python -m controller --health-file PATH`).

One JSON snapshot: resident memory, the Python heap traced by `tracemalloc` (when tracing is
on: `--tracemalloc`), and the node's counters (frames answered, replaced, overruns, ...). It is
replaced atomically every `every_s` and once more at exit, so a supervisor (`simhost soak`) or
an operator can read it at any moment without talking to the process.

| field | unit | what |
|---|---|---|
| `time` | s | wall clock (Unix time) of the snapshot |
| `uptime_s` | s | since the reporter started |
| `pid` | – | the controller's process id |
| `rss_bytes` | bytes | resident set size (Linux `/proc`; 0 elsewhere) |
| `traced_bytes`, `traced_peak_bytes` | bytes | `tracemalloc` current and peak; null when not tracing |
| `stats` | counts | the node's counters (`controller.node.NodeStats`) |
| `final` | bool | written at exit |
"""

from __future__ import annotations

import json
import logging
import os
import threading
import time
import tracemalloc
from collections.abc import Callable, Mapping
from typing import Any

from protocol.helpers.atomic_files import write_atomic
from protocol.helpers.measurement import rss_bytes


def snapshot(stats: Mapping[str, int], started: float, final: bool = False) -> dict[str, Any]:
    """The health fields now (module table); `started` is the reporter's `time.monotonic()` at start."""
    traced = tracemalloc.get_traced_memory() if tracemalloc.is_tracing() else None
    return {
        "time": time.time(),
        "uptime_s": round(time.monotonic() - started, 3),
        "pid": os.getpid(),
        "rss_bytes": rss_bytes(),
        "traced_bytes": traced[0] if traced else None,
        "traced_peak_bytes": traced[1] if traced else None,
        "stats": dict(stats),
        "final": final,
    }


class HealthReporter:
    """`with HealthReporter(path, stats):` writes a snapshot every `every_s` [s] from a thread of
    its own, and a final one when the block ends. `stats()` returns the counters to include; it is
    called from that thread (plain ints read under the GIL)."""

    def __init__(self, path: str | os.PathLike[str], stats: Callable[[], Mapping[str, int]],
                 every_s: float = 5.0, log: logging.Logger | None = None) -> None:
        if not every_s > 0:
            raise ValueError(f"every_s: expected > 0 s, got {every_s}")
        self.path = os.fspath(path)
        self.stats = stats
        self.every_s = every_s
        self.log = log or logging.getLogger("controller.health")
        self.failures = 0  # snapshots that could not be written (logged once)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="health", daemon=True)
        self._started = time.monotonic()

    def __enter__(self) -> "HealthReporter":
        self._started = time.monotonic()
        self.write()
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=self.every_s + 5.0)
        self.write(final=True)

    def _run(self) -> None:
        while not self._stop.wait(self.every_s):
            self.write()

    def write(self, final: bool = False) -> None:
        """Write one snapshot now; a failure is counted and logged (the first), never raised."""
        try:
            data = json.dumps(snapshot(self.stats(), self._started, final)).encode()
            write_atomic(self.path, data)
        except (OSError, ValueError, TypeError) as exc:
            self.failures += 1
            if self.failures == 1:
                self.log.error("health: cannot write %s: %s", self.path, exc)
