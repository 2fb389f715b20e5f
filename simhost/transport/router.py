"""A Zenoh router on loopback, and the client configs that reach it (fleets, partition tests).

The `eclipse-zenoh` wheel ships no `zenohd`, so the router is a process of our own: one Zenoh
session in `router` mode, written with the Python API (the same Rust runtime `zenohd` runs),
listening on one loopback endpoint, multicast scouting and gossip off. Robots and controllers
join it in `client` mode (`client_config`): a client talks only through its router, listens
nowhere, and after losing the router tries again every `reconnect_ms` (Zenoh's default waits
1 s and more between attempts; measured in `docs/reliability.md`, "Partitions").

    python -m simhost.transport.router --listen tcp/127.0.0.1:7447

Configs are written as JSON (a subset of JSON5) for `--zenoh-config` / `ZenohSettings.config_file`,
which checks them (`protocol.transport.check_file_config`: scouting off, loopback only); the
endpoint to connect to is given beside them (`--connect`, `ZenohSettings.connect`).
"""

from __future__ import annotations

import argparse
import logging
import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from protocol.helpers.atomic_files import write_json
from protocol.helpers.cli_errors import OneLineParser, add_debug_option, run_main
from protocol.transport import ZenohSettings, check_endpoint, open_session
from simhost.transport.launch import module_process

LEASE_MS = 1000  # [ms] a silent link is declared gone after about this long (as deploy/zenoh/*)
RECONNECT_MS = 200  # [ms] a client's wait between attempts to reach its router again


def router_config(listen: str, lease_ms: int = LEASE_MS) -> dict:
    """A router listening on `listen` (loopback), multicast scouting and gossip off."""
    check_endpoint(listen)
    return {
        "mode": "router",
        "listen": {"endpoints": [listen]},
        "connect": {"endpoints": []},
        "scouting": {"multicast": {"enabled": False}, "gossip": {"enabled": False}},
        "transport": {"link": {"tx": {"lease": lease_ms}}},
    }


def client_config(reconnect_ms: int = RECONNECT_MS, lease_ms: int = LEASE_MS) -> dict:
    """A client of one router (its endpoint given with `--connect`): listens nowhere, no
    scouting, waits for the router as long as it takes at start (the robot may boot first) and
    tries again every `reconnect_ms` once it has lost it."""
    if reconnect_ms < 10:
        raise ValueError(f"reconnect_ms: expected >= 10, got {reconnect_ms}")
    return {
        "mode": "client",
        "listen": {"endpoints": []},
        "connect": {
            "endpoints": [],
            "timeout_ms": -1,
            "retry": {"period_init_ms": reconnect_ms, "period_max_ms": reconnect_ms, "period_increase_factor": 1.0},
        },
        "scouting": {"multicast": {"enabled": False}, "gossip": {"enabled": False}},
        "transport": {"link": {"tx": {"lease": lease_ms}}},
    }


def write_config(path: Path, config: dict) -> Path:
    """Write a Zenoh config file atomically (temp file + rename); returns `path`."""
    path = Path(path)
    write_json(path, config)
    return path


def client_settings(router: str, config_file: Path) -> ZenohSettings:
    """The body's (or any Python client's) settings for the router at `router`."""
    return ZenohSettings(connect=(router,), config_file=str(config_file))


def wait_listening(endpoint: str, timeout_s: float = 30.0, proc: subprocess.Popen | None = None) -> None:
    """Block until a TCP `endpoint` accepts connections; RuntimeError naming it after `timeout_s`
    (or at once when `proc`, the process that should listen, has exited)."""
    host, _, port = endpoint.partition("/")[2].rpartition(":")
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            with socket.create_connection((host.strip("[]"), int(port)), timeout=0.5):
                return
        except OSError:
            pass
        if proc is not None and proc.poll() is not None:
            raise RuntimeError(f"the router for {endpoint} exited with code {proc.returncode} before listening")
        if time.monotonic() >= deadline:
            raise RuntimeError(f"nothing listens on {endpoint} after {timeout_s:.0f} s")
        time.sleep(0.05)


@contextmanager
def router_process(listen: str, workdir: Path, log_path: Path | None = None) -> Iterator[subprocess.Popen]:
    """`python -m simhost.transport.router --listen <listen>` as its own process, listening when
    the block starts; stopped (SIGTERM, then SIGKILL) when it ends."""
    check_endpoint(listen)
    with module_process("simhost.transport.router", ["--listen", listen, "--config-dir", str(workdir)],
                        log_path) as proc:
        wait_listening(listen, proc=proc)
        yield proc


def run_router(listen: str, config_dir: Path, stop: threading.Event, log: logging.Logger) -> None:
    """Open the router session and keep it until `stop` is set."""
    config = write_config(Path(config_dir) / f"router-{os.getpid()}.json5", router_config(listen))
    with open_session(ZenohSettings(config_file=str(config))) as session:
        log.info("router %s listening on %s", session.zid(), listen)
        while not stop.wait(0.5):
            pass
    log.info("router stopped")


def main(argv: list[str] | None = None) -> int:
    p = OneLineParser(prog="python -m simhost.transport.router", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--listen", required=True, help="loopback endpoint, e.g. tcp/127.0.0.1:7447")
    p.add_argument("--config-dir", type=Path, default=None, help="where its config file goes (default: a temp dir)")
    add_debug_option(p)
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, stream=sys.stderr, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    try:
        check_endpoint(args.listen)
    except ValueError as exc:
        print(f"router: bad setting: {exc}", file=sys.stderr)
        return 2
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    with tempfile.TemporaryDirectory(prefix="mbcx-router-") as tmp:
        run_router(args.listen, args.config_dir or Path(tmp), stop, logging.getLogger("router"))
    return 0


if __name__ == "__main__":
    sys.exit(run_main("router", main))
