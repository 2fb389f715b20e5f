"""Starting the controller as its own process (the runner, `make run` and the tests use this).

A separate command, never a fork of this process: Zenoh sessions do not survive fork
(ZENOH_NOTES.md)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Iterator

ROOT = Path(__file__).resolve().parents[2]


@contextmanager
def module_process(
    module: str, args: list[str], log_path: Path | None = None, stop_timeout_s: float = 10.0
) -> Iterator[subprocess.Popen]:
    """`python -m <module> <args>` as its own process (output to `log_path`); stopped with
    SIGTERM, then SIGKILL after `stop_timeout_s`, when the block ends."""
    log: IO[bytes] | int = open(log_path, "wb") if log_path else subprocess.DEVNULL
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))
    proc = subprocess.Popen([sys.executable, "-m", module, *args], cwd=ROOT, stdout=log,
                            stderr=subprocess.STDOUT, env=env)
    try:
        yield proc
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
            try:
                proc.wait(timeout=stop_timeout_s)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        if not isinstance(log, int):
            log.close()


@contextmanager
def controller_process(
    endpoint: str,
    *,
    robot_id: str = "robot0",
    timing: str = "lockstep",
    memory: Path | None = None,
    agent: dict | None = None,
    log_path: Path | None = None,
    extra_args: tuple[str, ...] = (),
    zenoh_config: Path | None = None,
) -> Iterator[subprocess.Popen]:
    """`python -m controller` listening on `endpoint`; stopped with SIGTERM (then SIGKILL) at exit.
    With `zenoh_config` (a client config, `simhost.transport.router.client_config`) it joins
    the router at `endpoint` instead of listening."""
    where = ["--zenoh-config", str(zenoh_config), "--connect", endpoint] if zenoh_config else ["--listen", endpoint]
    args = ["--robot-id", robot_id, "--timing", timing, *where]
    if memory is not None:
        args += ["--memory", str(memory)]
    if agent:
        args += ["--agent", json.dumps(agent)]
    with module_process("controller", args + list(extra_args), log_path) as proc:
        yield proc
