"""Every file a command reads, corrupt: one line naming the file, exit status 2, no traceback.

For each file kind (episode sets, scene files of every format the scene loader takes, memory
files, recordings, configs, a results directory's run.json and trials.jsonl, the paper's figures,
an earlier `speed --json`) and each command that reads it, the file is fed as garbage bytes,
truncated JSON, valid JSON of the wrong shape and an empty file, through the command's `main`
in this process (`run_main`, as `python -m …` runs it; no subprocesses: they are slow). The
command must stop before any work with exit status 2 and, as its last line on stderr, one line
that starts with the program and names the file; no traceback anywhere. (pybullet's own C-level
warnings go to the file descriptors, not to `sys.stderr`, and are not checked.)
"""

from __future__ import annotations

import gzip
import logging
from pathlib import Path
from typing import Callable

import numpy as np
import pytest

from protocol.helpers.cli_errors import run_main

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / "docs" / "results-data" / "bench"

CORRUPT = {
    "garbage": b"\x00\xff\xfe garbage \x89PNG\r\n\x1a\n",
    "truncated": b'{"episodes": [{"episode_id": "a", ',
    "shape": b"[1, 2, 3]",
    "empty": b"",
}
SCENE_SUFFIXES = (".json", ".urdf", ".obj", ".ply", ".glb", ".gltf")


def _simhost(argv: list[str]) -> int:
    from simhost.__main__ import main

    return main(argv)


def _controller(argv: list[str]) -> int:
    from controller.__main__ import main

    return main(argv)


def _protocol_replay(argv: list[str]) -> int:
    from protocol.replay import main

    return main(argv)


def _deploy_ros2(argv: list[str]) -> int:
    from deploy.ros2.adapter import main

    return main(argv)


PROGRAMS: dict[str, Callable[[list[str]], int]] = {
    "simhost": _simhost, "controller": _controller, "protocol.replay": _protocol_replay, "deploy.ros2": _deploy_ros2,
}


@pytest.fixture(autouse=True)
def _no_logging_setup(monkeypatch):
    """The commands call logging.basicConfig; once per process it would bind a handler to the first
    test's captured stderr."""
    monkeypatch.setattr(logging, "basicConfig", lambda *a, **k: None)


def refused(capsys, prog: str, argv: list[str], bad: Path) -> str:
    """Run `prog argv`; check exit 2, no traceback, and a last stderr line of `prog` naming `bad`."""
    status = run_main(prog, PROGRAMS[prog], argv)
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert status == 2, f"exit {status}; stderr: {err[-2000:]}"
    assert "Traceback" not in err, err[-2000:]
    assert lines and lines[-1].startswith(f"{prog}:"), err
    assert str(bad) in lines[-1] or bad.name in lines[-1], f"the line does not name {bad}: {lines[-1]}"
    assert sum(line.startswith(f"{prog}:") for line in lines) == 1, f"more than one error line: {err}"
    return lines[-1]


def corrupt(tmp_path: Path, name: str, kind: str, wrap_gzip: bool = False) -> Path:
    path = tmp_path / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(gzip.compress(CORRUPT[kind], mtime=0) if wrap_gzip else CORRUPT[kind])
    return path


KINDS = sorted(CORRUPT)


# --- episode sets -----------------------------------------------------------------------------------

@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("name, wrap", [("set.json", False), ("set.json.gz", False), ("set.json.gz", True)],
                         ids=["json", "gz-not-gzip", "gz"])
def test_episode_set(capsys, tmp_path, kind, name, wrap):
    bad = corrupt(tmp_path, name, kind, wrap)
    refused(capsys, "simhost", ["bench", "--episodes", str(bad), "--out", str(tmp_path / "out")], bad)


# --- scene files, every format the loader takes -----------------------------------------------------

@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("suffix", SCENE_SUFFIXES)
def test_scene_file_run(capsys, tmp_path, kind, suffix):
    bad = corrupt(tmp_path, f"scene{suffix}", kind)
    refused(capsys, "simhost", ["run", "--scene-file", str(bad), "--out", str(tmp_path / "out")], bad)


@pytest.mark.parametrize("suffix", SCENE_SUFFIXES)
def test_scene_file_episodes(capsys, tmp_path, suffix):
    bad = corrupt(tmp_path, f"scene{suffix}", "garbage")
    refused(capsys, "simhost", ["episodes", "--motor", "discrete", "--scenes", str(bad),
                                "--out", str(tmp_path / "eps.json")], bad)


@pytest.mark.parametrize("suffix", (".obj", ".urdf"))
def test_scene_json_naming_a_corrupt_mesh(capsys, tmp_path, suffix):
    bad = corrupt(tmp_path, f"room{suffix}", "garbage")
    scene = tmp_path / "scene.json"
    scene.write_text('{"scene_id": "mine", "bounds": [-3, -3, 3, 3], "mesh_path": "%s"}' % bad.name)
    refused(capsys, "simhost", ["run", "--scene-file", str(scene), "--out", str(tmp_path / "out")], bad)


# --- recordings --------------------------------------------------------------------------------------

@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("prog, argv", [("simhost", ["replay"]), ("protocol.replay", [])], ids=["simhost", "protocol"])
def test_recording(capsys, tmp_path, kind, prog, argv):
    bad = corrupt(tmp_path, "run.mcap", kind)
    refused(capsys, prog, [*argv, str(bad)], bad)


def test_recording_cut_short(capsys, tmp_path):
    from protocol.recording import McapRecorder

    whole = tmp_path / "whole.mcap"
    with McapRecorder(whole, metadata={"controller_agent": "{}"}):
        pass
    bad = tmp_path / "cut.mcap"
    bad.write_bytes(whole.read_bytes()[: max(9, whole.stat().st_size // 2)])
    refused(capsys, "simhost", ["replay", str(bad)], bad)


# --- memory files ------------------------------------------------------------------------------------

@pytest.mark.parametrize("kind", KINDS)
def test_memory_file(capsys, tmp_path, kind):
    bad = corrupt(tmp_path, "memory.mbcx", kind)
    refused(capsys, "controller", ["--memory", str(bad)], bad)


@pytest.mark.parametrize("damage", ["cut", "flipped"])
def test_memory_file_damaged(capsys, tmp_path, damage):
    from controller import memory_store

    data = bytearray(memory_store.pack({"w": np.arange(4000, dtype=np.float32)}, {"settings": {}}))
    if damage == "cut":
        data = data[: len(data) // 2]
    else:
        data[len(data) // 2] ^= 0xFF
    bad = tmp_path / "memory.mbcx"
    bad.write_bytes(bytes(data))
    refused(capsys, "controller", ["--memory", str(bad)], bad)


# --- configs -----------------------------------------------------------------------------------------

@pytest.mark.parametrize("kind", KINDS)
def test_zenoh_config(capsys, tmp_path, kind):
    bad = corrupt(tmp_path, "zenoh.json5", kind)
    refused(capsys, "controller", ["--zenoh-config", str(bad)], bad)


@pytest.mark.parametrize("kind", ["garbage", "truncated", "shape", "empty"])
def test_deploy_config(capsys, tmp_path, kind):
    bad = corrupt(tmp_path, "robot.json", kind)
    refused(capsys, "deploy.ros2", ["--config", str(bad)], bad)


# --- results directories on resume, and the files a report reads ------------------------------------

@pytest.mark.parametrize("kind", KINDS + ["no-fields"])
@pytest.mark.parametrize("command", [["bench", "--quick"], ["sweep", "--quick"]], ids=["bench", "sweep"])
def test_run_json_on_resume(capsys, tmp_path, kind, command):
    out = tmp_path / "out"
    out.mkdir()
    bad = out / "run.json"
    bad.write_bytes(b"{}" if kind == "no-fields" else CORRUPT[kind])
    if kind == "no-fields":  # readable, but holds other settings than the command's: named by the directory
        line = refused(capsys, "simhost", [*command, "--out", str(out)], out)
        assert "other settings" in line
        return
    refused(capsys, "simhost", [*command, "--out", str(out)], bad)


def _results_dir(tmp_path: Path, run: bytes, trials: bytes) -> Path:
    out = tmp_path / "bench"
    out.mkdir()
    (out / "run.json").write_bytes(run)
    (out / "trials.jsonl").write_bytes(trials)
    return out


def _committed_trials(n: int = 3) -> bytes:
    return b"".join(line + b"\n" for line in (BENCH / "trials.jsonl").read_bytes().splitlines()[:n])


@pytest.mark.parametrize("kind", KINDS)
def test_report_run_json(capsys, tmp_path, kind):
    out = _results_dir(tmp_path, CORRUPT[kind], _committed_trials())
    refused(capsys, "simhost", ["report", "--bench", str(out), "--out", str(tmp_path / "r.md")], out / "run.json")


@pytest.mark.parametrize("kind", ["garbage", "truncated", "shape"])  # an empty one is "no results"
def test_report_trials_jsonl(capsys, tmp_path, kind):
    out = _results_dir(tmp_path, (BENCH / "run.json").read_bytes(), _committed_trials() + CORRUPT[kind] + b"\n")
    line = refused(capsys, "simhost", ["report", "--bench", str(out), "--out", str(tmp_path / "r.md")],
                   out / "trials.jsonl")
    assert "line 4" in line


def test_resume_drops_a_torn_trials_jsonl_instead(tmp_path, caplog):
    # on resume a trials.jsonl cut mid-line (a crash) is repaired, not refused: its unreadable lines rerun
    from simhost.experiments.results_log import ResultsLog

    out = tmp_path / "out"
    out.mkdir()
    (out / "trials.jsonl").write_bytes(_committed_trials(1) + CORRUPT["garbage"] + CORRUPT["truncated"])
    log = ResultsLog(out, {"kind": "bench"})
    assert len(log.finished) <= 1 and "unreadable" in caplog.text


@pytest.mark.parametrize("kind", KINDS)
def test_paper_figures(capsys, tmp_path, kind):
    bad = corrupt(tmp_path, "paper.json", kind)
    refused(capsys, "simhost", ["bench", "--quick", "--paper", str(bad), "--out", str(tmp_path / "out")], bad)
    refused(capsys, "simhost", ["report", "--bench", str(BENCH), "--paper", str(bad),
                                "--out", str(tmp_path / "r.md")], bad)


def test_findings_not_text(capsys, tmp_path):
    bad = corrupt(tmp_path, "findings.md", "garbage")
    refused(capsys, "simhost", ["report", "--bench", str(BENCH), "--findings", str(bad),
                                "--out", str(tmp_path / "r.md")], bad)


@pytest.mark.parametrize("kind", KINDS)
def test_speed_compare(capsys, tmp_path, kind):
    bad = corrupt(tmp_path, "speed.json", kind)
    refused(capsys, "simhost", ["speed", "--compare", str(bad), "--samples", "1"], bad)
