"""The controller on aarch64 (qemu-user) computes what it computes on x86-64 (docs/cross-architecture.md).

These tests build the aarch64 environment when it is missing (tests/cross_arch/arm64_env.py, a few
minutes; then cached) and fail, not skip, when it cannot be built: the check is only a check if
it runs. They take several minutes: qemu-user emulates every aarch64 instruction.

With ``MBCX_CROSS_ARCH_RESULTS=DIR`` set, each test also writes what it found into DIR as JSON
(``tests/cross_arch/timed_check.py`` sets it to keep the results under docs/results-data)."""

from __future__ import annotations

import copy
import os
import subprocess
import time
from pathlib import Path

import pytest

from protocol.helpers.atomic_files import write_json
from tests.cross_arch.arm64_env import Arm64Env, EnvError, ensure
from tests.cross_arch.compare import REPO, Case, agrees, compare, cores, format_cores, format_table, table
from tests.cross_arch.end_to_end import end_to_end, format_report
from tests.cross_arch.install import install

# the controller's tests whose results could depend on the CPU: the vision and its portable cv2
# operations, the central complex's trigonometry, memory files and consolidation, and the authors'
# A2 run replayed frame by frame (float bearings and escapes). The MB's quantisation, kWTA and
# learning are integer or elementwise and its tests slow under emulation (the comparison runs them)
ON_AARCH64 = ("test_portable_cv2.py", "test_vision.py", "test_sampled_dog.py", "test_central_complex.py",
              "test_memory_consolidation.py", "test_memory_file.py",
              "test_authors_velocity_replay.py::test_every_frame_of_the_authors_a2_replays_exactly")


RESULTS = "MBCX_CROSS_ARCH_RESULTS"


def keep(name: str, data: dict) -> None:
    """Write ``data`` as DIR/name when $MBCX_CROSS_ARCH_RESULTS names a folder (atomically)."""
    folder = os.environ.get(RESULTS)
    if not folder:
        return
    write_json(Path(folder) / name, data, newline=True)


@pytest.fixture(scope="module")
def arm64() -> Arm64Env:
    try:
        return ensure()
    except EnvError as exc:
        pytest.fail(f"the aarch64 environment cannot be built: {exc}")


@pytest.mark.timeout(3600)
def test_the_controllers_tests_pass_on_aarch64(arm64: Arm64Env) -> None:
    files = [f"tests/controller/{name}" for name in ON_AARCH64]
    started = time.monotonic()
    done = subprocess.run(arm64.python("-m", "pytest", "-q", "-p", "no:cacheprovider", "-o", "timeout=1800", *files),
                          cwd=REPO, env=arm64.environ(REPO), capture_output=True, text=True)
    summary = done.stdout.strip().splitlines()[-1] if done.stdout.strip() else ""
    keep("controller_tests_on_aarch64.json", {"tests": files, "exit": done.returncode, "summary": summary,
                                              "machine": f"qemu-user ({arm64.home.name})",
                                              "wall_s": round(time.monotonic() - started, 1)})
    assert done.returncode == 0, done.stdout[-6000:] + done.stderr[-3000:]
    assert " passed" in summary


@pytest.mark.timeout(3600)
def test_every_profile_motor_and_size_computes_the_same(arm64: Arm64Env, tmp_path_factory) -> None:
    result = compare(tmp_path_factory.mktemp("cross_arch"), env=arm64)
    keep("compare.json", result)
    text = format_table(result)
    print(text)
    assert result["agree"], text


@pytest.mark.timeout(3600)
def test_the_cores_of_the_boards_compute_the_same(arm64: Arm64Env, tmp_path_factory) -> None:
    """qemu's default CPU has every extension it implements; a Raspberry Pi's core has fewer, and cv2
    and numpy choose their code by what the CPU has: the boards' cores, emulated, on a short run."""
    result = cores(tmp_path_factory.mktemp("cores"), env=arm64)
    keep("cores.json", result)
    text = format_cores(result)
    print(text)
    assert result["agree"], text


@pytest.mark.timeout(1800)
def test_the_robots_install_runs_on_aarch64(arm64: Arm64Env, tmp_path_factory) -> None:
    """deploy/README.md's install for a Raspberry Pi: binary wheels only, and the installed package runs."""
    result = install(tmp_path_factory.mktemp("install"), env=arm64)
    keep("install.json", result)
    assert result["ok"], result["checks"]
    assert {w["name"] for w in result["installed"]} >= {"mbcx", "numpy", "opencv_python_headless", "eclipse_zenoh",
                                                         "msgpack"}


@pytest.mark.timeout(3600)
def test_end_to_end_across_machines(arm64: Arm64Env, tmp_path_factory) -> None:
    report = end_to_end(tmp_path_factory.mktemp("end_to_end"), env=arm64)
    keep("end_to_end.json", report)
    text = format_report(report)
    print(text)
    assert report["agree"], text


def test_the_comparison_sees_one_differing_frame() -> None:
    """The table's verdict can fail: one frame's PN bytes, or one trial's checksum, differ."""
    frame = {"trial": 1, "pn": "a", "winners": "b", "command": [1, "discrete", "left", 0.0, 0.0]}
    later = {**frame, "trial": 2}
    trace = {"frames": [frame, later], "trials": [{"trial": 1, "memory_checksum": "m1"},
                                                  {"trial": 2, "memory_checksum": "m2"}],
             "vision_sources": {}, "loaded_checksum": "m1"}
    resumed = {**trace, "frames": [later], "trials": [{"trial": 2, "memory_checksum": "m2"}]}
    traces = {p: copy.deepcopy(trace) for p in ("published", "paper", "mbcx")}
    resumes = {p: resumed for p in ("published", "paper", "mbcx")}
    case = Case("discrete", 64)
    assert all(agrees(r) for r in table(case, traces, traces, resumes, resumes))
    other = copy.deepcopy(traces)
    other["paper"]["frames"][1]["pn"] = "c"
    assert [agrees(r) for r in table(case, traces, other, resumes, resumes)] == [True, False, True]
    other = copy.deepcopy(traces)
    other["mbcx"]["trials"][0]["memory_checksum"] = "m1'"
    assert [agrees(r) for r in table(case, traces, other, resumes, resumes)] == [True, True, False]
