"""The options `bench`, `sweep` and `conformance` share: how many workers, on which transport and
backend, with the body's options (`options.py`: camera, chassis, task)."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from protocol.helpers.cli_errors import UsageError
from simhost.cli.options import add_camera_options, add_senses_options, add_chassis_option, add_task_option
from simhost.experiments.links import TRANSPORTS
from simhost.experiments.runner import BACKENDS
from simhost.experiments.workers import PoolSettings


def add_evaluation_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                   help="jobs run at once (default: cores); with --backend ray, the local Ray's CPUs")
    p.add_argument("--transport", choices=TRANSPORTS, default="inproc",
                   help="inproc: the controller in each worker's process (fastest, the default); zenoh: each"
                        " worker talks to its own controller process over Zenoh on loopback, as a robot does;"
                        " both give the same trial lines")
    p.add_argument("--backend", choices=BACKENDS, default="local",
                   help="local: worker processes on this machine; ray: one Ray task per job (pip install -e"
                        " '.[cluster]'; docs/scaling.md)")
    p.add_argument("--address", default=None,
                   help="--backend ray: a running cluster's address (e.g. 127.0.0.1:6379); default: start a"
                        " local Ray with --workers CPUs on 127.0.0.1")
    p.add_argument("--max-attempts", type=int, default=2, help="attempts per job before it is reported failed")
    p.add_argument("--job-timeout", type=float, default=3 * 3600.0, help="[s] a job running longer is stopped")
    add_task_option(p)
    add_chassis_option(p)
    add_camera_options(p)
    add_senses_options(p)


def pool_settings(args: argparse.Namespace, out: Path) -> PoolSettings:
    if args.address is not None and args.backend != "ray":
        raise UsageError("--address: only with --backend ray")
    try:
        return PoolSettings(workers=args.workers, log_dir=out / "logs", max_attempts=args.max_attempts,
                            job_timeout_s=args.job_timeout, transport=args.transport)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
