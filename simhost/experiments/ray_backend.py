"""Ray as the cluster engine (`--backend ray`, optional extra ``pip install -e '.[cluster]'``).

Each episode job is one Ray task declaring the one CPU it needs (``inproc``: body and controller
in one process; ``zenoh``: a body and its controller process that take turns in lockstep). A task
opens its own link (`links.open_link`), runs the job with the per-job timeout inside it
(`jobs.run_job(timeout_s=...)`), and returns the job's result or its failure. The coordinator
(this process) submits all jobs, collects results as they finish (`ray.wait`) and hands them to
the same callbacks as the local pool (`workers.WorkerPool.run`): the same `trials.jsonl`, appended
as they arrive, the same progress bar. A task whose worker died (the process was killed, the node
was lost) or that failed is retried the same way, up to `max_attempts` in all.

With no address, a local Ray is started with `workers` CPUs, on loopback only: single-node mode
(`RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0`, which makes Ray bind its servers to 127.0.0.1), no
dashboard, no usage statistics. With an address (`ray start --head` elsewhere), the driver joins
that cluster; the project must be installed on every node (docs/scaling.md). An address on
loopback is a cluster on this machine: the driver then takes Ray's single-node mode too (without
it, it looks for its node on the machine's network address and waits for a GCS it cannot reach).

The controller never imports Ray; nor does anything in simhost but this module, and only when a
Ray pool is opened.
"""

from __future__ import annotations

import logging
import os
import traceback
from typing import Callable, Iterable

from simhost.experiments.jobs import EpisodeJob, JobResult, job_from_dict, job_to_dict
from simhost.experiments.workers import PoolSettings

log = logging.getLogger("simhost.experiments.ray_backend")

LOOPBACK_ENV = {"RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0",  # single node: servers on 127.0.0.1 only
                "RAY_USAGE_STATS_ENABLED": "0"}  # no usage report leaves the machine


def run_job_task(job: dict, transport: str, timeout_s: float) -> tuple[str, object]:
    """The body of one Ray task: ("done", JobResult) or ("failed", reason)."""
    from simhost.experiments.jobs import JobFailed, run_job
    from simhost.experiments.links import open_link

    episode = job_from_dict(job)
    robot_id = f"ray{os.getpid()}"
    try:
        with open_link(transport, robot_id) as (link, _):
            return "done", run_job(link, episode, timeout_s=timeout_s)
    except JobFailed as exc:
        return "failed", str(exc)
    except Exception as exc:  # noqa: BLE001 - reported, the pool goes on
        return "failed", f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=4)[-1500:]}"


def _import_ray(local: bool):
    if local:
        for key, value in LOOPBACK_ENV.items():
            os.environ.setdefault(key, value)  # read by Ray when it is imported and by its processes
    try:
        import ray
    except ImportError:
        raise SystemExit("--backend ray needs Ray: pip install -e '.[cluster]'") from None
    return ray


def _on_loopback(address: str) -> bool:
    host = address.rsplit(":", 1)[0].strip("[]")
    return host in ("localhost", "127.0.0.1", "::1") or host.startswith("127.")


class RayPool:
    """`with RayPool(settings, address) as pool: pool.run(jobs, on_done, on_failed)` — the
    interface of `workers.WorkerPool`."""

    def __init__(self, settings: PoolSettings, address: str | None = None) -> None:
        self.settings = settings
        self.address = address
        self.restarts = 0  # tasks rerun because their worker died
        self._ray = None
        self._started_here = False

    def __enter__(self) -> "RayPool":
        ray = _import_ray(local=self.address is None or _on_loopback(self.address))
        if ray.is_initialized():
            self._ray = ray
            return self
        if self.address is None:
            ray.init(address="local", num_cpus=self.settings.workers, include_dashboard=False,
                     _node_ip_address="127.0.0.1", log_to_driver=False, logging_level=logging.WARNING)
        else:
            ray.init(address=self.address, log_to_driver=False, logging_level=logging.WARNING)
        self._ray, self._started_here = ray, True
        return self

    def __exit__(self, *exc: object) -> None:
        if self._ray is not None and self._started_here:
            self._ray.shutdown()
        self._ray = None

    def run(self, jobs: Iterable[EpisodeJob], on_done: Callable[[JobResult], None],
            on_failed: Callable[[EpisodeJob, int, str, bool], None]) -> None:
        """Run `jobs`; callbacks as `WorkerPool.run`."""
        ray, s = self._ray, self.settings
        assert ray is not None, "use RayPool as a context manager"
        task = ray.remote(num_cpus=1, max_retries=0)(run_job_task)
        running: dict = {}  # object ref -> (job, attempt)

        def submit(job: EpisodeJob, attempt: int) -> None:
            running[task.remote(job_to_dict(job), s.transport, s.job_timeout_s)] = (job, attempt)

        def retry_or_give_up(job: EpisodeJob, attempt: int, reason: str) -> None:
            final = attempt >= s.max_attempts
            on_failed(job, attempt, reason, final)
            if not final:
                submit(job, attempt + 1)

        for job in jobs:  # Ray schedules them as CPUs free up, in submission order
            submit(job, 1)
        while running:
            ready, _ = ray.wait(list(running), num_returns=1)
            ref = ready[0]
            job, attempt = running.pop(ref)
            try:
                kind, value = ray.get(ref)
            except (ray.exceptions.WorkerCrashedError, ray.exceptions.NodeDiedError,
                    ray.exceptions.RayTaskError) as exc:
                self.restarts += 1
                retry_or_give_up(job, attempt, f"Ray worker died while running it: {type(exc).__name__}: {exc}"[:1500])
                continue
            if kind == "done":
                on_done(value)  # type: ignore[arg-type]
            else:
                retry_or_give_up(job, attempt, str(value))
