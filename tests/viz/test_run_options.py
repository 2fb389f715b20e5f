"""`simhost run --record --video --live` end to end (pybullet body, controller process, live view
process): the command succeeds and leaves a recording with both kinds of channels, one video per
trial, and a live view that subscribed."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
from pathlib import Path

from mcap.reader import make_reader

ROOT = Path(__file__).resolve().parents[2]


def test_simhost_run_records_films_and_serves(tmp_path: Path) -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    out = tmp_path / "run"
    done = subprocess.run([sys.executable, "-m", "simhost", "run", "--motor", "velocity", "--trials", "2",
                           "--frames", "30", "--record", str(out / "run.mcap"), "--video", "--live",
                           "--live-port", str(port), "--hold", "0", "--out", str(out), "--senses", "typical"],
                          cwd=ROOT, capture_output=True, text=True, timeout=240)
    assert done.returncode == 0, done.stderr[-3000:]
    assert f"live view on ws://127.0.0.1:{port}" in done.stdout
    assert "live view: subscribed" in (out / "live.log").read_text()
    with open(out / "run.mcap", "rb") as f:
        summary = make_reader(f).get_summary()
    encodings = {c.topic: c.message_encoding for c in summary.channels.values()}
    assert encodings["mbcx/robot0/frame"] == "msgpack" and encodings["/robot0/camera"] == "protobuf"
    assert summary.statistics.channel_message_counts  # messages were written
    by_topic = {c.topic: summary.statistics.channel_message_counts.get(i, 0) for i, c in summary.channels.items()}
    assert by_topic["/robot0/true_path"] == 2  # the truth beside the odometry, once a trial
    body = json.loads((out / "results.json").read_text())["body"]
    assert body["senses"]["odometry"]["pose"] == "dead_reckoning" and body["senses"]["bumpers"]["layout"] == "create3"
    videos = sorted((out / "video").glob("trial_*.mp4"))
    assert [v.name for v in videos] == ["trial_01.mp4", "trial_02.mp4"]
    assert "video " in done.stdout and "recorded " in done.stdout


def test_run_live_keeps_serving_after_the_run_for_hold_seconds(tmp_path: Path) -> None:
    """`run --live --hold 20`: once the run is over the live view is still up; a client that joins
    then is served every channel, and the scene and goal (sent again every second)."""
    import time

    from simhost.viz.ws_client import FoxgloveClient

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "simhost", "run", "--trials", "1", "--frames", "20", "--live",
                             "--live-port", str(port), "--hold", "20", "--out", str(out)],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        lines = []
        for line in proc.stdout:  # type: ignore[union-attr]
            lines.append(line)
            if "the run is over; live view still on" in line:
                break
        assert any("closing in 20 s" in line for line in lines), lines
        started = time.monotonic()
        client = FoxgloveClient(f"ws://127.0.0.1:{port}", seconds=10.0).start()
        time.sleep(4.0)  # the static channels are sent every second
        client.join()
        assert time.monotonic() - started < 20, "the client was served while the run held"
        topics = {c["topic"] for c in client.channels.values()}
        assert {"/robot0/camera", "/scene", "/robot0/goal"} <= topics, topics
        assert client.messages.get("/scene"), {t: len(m) for t, m in client.messages.items()}
        assert proc.wait(timeout=60) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
