"""`--record`, `--video` and `--live` for the commands that run episodes (`simhost run`,
`simhost record`): what they attach to the body's link, in one place.

- `--record PATH.mcap`: the raw protocol channels (`protocol/recording.py`, read by `simhost
  replay`) and the Foxglove channels (`viz/channels.py`) in one file;
- `--video`: one MP4 per trial (`viz/video.py`) in `<out>/video/`;
- `--live`: the live view (`viz/live.py`) as its own process beside the run.

Recording and video are drawn by one worker thread off the body's loop (`viz/stream.py`).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import threading
import time
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path

from simhost.world.scene_model import Scene
from simhost.world.scene_json import save_scene_json

READY = "live view: subscribed"  # what `protocol.liveview` prints once its subscribers are declared
VIZ_EXTRA = "the Foxglove SDK is not installed: install the viz extra (pip install -e '.[viz]')"


def require_foxglove(what: str) -> None:
    """SystemExit naming the missing extra when `foxglove-sdk` is absent."""
    if importlib.util.find_spec("foxglove") is None:
        raise SystemExit(f"{what}: {VIZ_EXTRA}")


def add_options(p: argparse.ArgumentParser, record: bool = True) -> None:
    if record:
        p.add_argument("--record", type=Path, default=None, metavar="PATH.mcap",
                       help="record the run to MCAP: protocol channels (for replay) and Foxglove channels")
    p.add_argument("--video", action="store_true", help="write one MP4 per trial to <out>/video/")
    p.add_argument("--live", action="store_true",
                   help="serve the run to Foxglove / Lichtblick on ws://127.0.0.1:<live-port> (a process beside the run)")
    p.add_argument("--live-port", type=int, default=8765, help="the live view's WebSocket port on 127.0.0.1")
    p.add_argument("--hold", type=float, default=None, metavar="SECONDS",
                   help="--live: after the run, keep serving this long (default: until Ctrl-C); watch at the"
                        " robot's own pace with --timing realtime")


@dataclass
class Attached:
    """What was attached to a link (for the summary printed after the run)."""

    recorder: object | None = None  # protocol.recording.McapRecorder
    video: object | None = None  # simhost.viz.video.VideoView
    robot_id: str = ""

    def on_trial(self, record: object) -> None:
        """After each trial: a recording gets the trial's true path (`simhost.viz.recording.TruePaths`)."""
        if self.recorder is not None:
            from simhost.viz.recording import TruePaths

            TruePaths(self.recorder, self.robot_id)(record)  # type: ignore[arg-type]

    def describe(self) -> list[str]:
        lines = []
        if self.recorder is not None:
            counts = {topic: n for topic, n in self.recorder.counts.items()}  # type: ignore[attr-defined]
            lines.append(f"recorded {self.recorder.path}: {json.dumps(counts)} messages per channel")  # type: ignore[attr-defined]
        if self.video is not None:
            for trial, path in self.video.files.items():  # type: ignore[attr-defined]
                lines.append(f"video {path}: {self.video.frames_written[trial]} frames")  # type: ignore[attr-defined]
        return lines


def attach(stack: ExitStack, link, *, robot_id: str, scene: Scene, record: Path | None, metadata: dict[str, str],
           video_dir: Path | None, robot_height: float = 1.5) -> Attached:
    """Enter a recorder and / or a video writer into `stack` (before the episode runs; they close
    before the link, which must have been entered earlier) and tap `link` for them."""
    attached = Attached(robot_id=robot_id)
    if record is None and video_dir is None:
        return attached
    from protocol.liveview.stream import RunStream, TapWorker

    views = []
    if record is not None:
        require_foxglove("--record")
        from protocol.recording import McapRecorder
        from protocol.liveview.channels import FoxgloveView
        from simhost.viz.recording import McapSink, channel_specs

        recorder = stack.enter_context(McapRecorder(record, robot_id, metadata, extra_channels=channel_specs(robot_id)))
        link.taps.append(recorder.tap)
        attached.recorder = recorder
        views.append(FoxgloveView(McapSink(recorder), robot_id, scene=scene))
    if video_dir is not None:
        from simhost.viz.video import VideoSettings, VideoView

        attached.video = VideoView(video_dir, scene, VideoSettings(robot_height=robot_height))
        views.append(attached.video)
    worker = stack.enter_context(TapWorker(RunStream(robot_id, views)))  # exits before the recorder
    link.taps.append(worker.tap)
    fan_out = [worker.tap] + ([attached.recorder.tap] if attached.recorder is not None else [])  # type: ignore[attr-defined]

    def on_telemetry(sample) -> None:
        payload, now = sample.payload.to_bytes(), time.perf_counter_ns()
        for tap in fan_out:
            tap(link.keys.telemetry, payload, "in", now)

    subscriber = link.session.declare_subscriber(link.keys.telemetry, on_telemetry)
    stack.callback(_undeclare, subscriber)  # before the worker and the recorder close
    return attached


def _undeclare(subscriber) -> None:
    try:
        subscriber.undeclare()
    except Exception:  # the session was closed first: the subscriber went with it
        pass


def start_live(stack: ExitStack, *, endpoint: str, robot_id: str, port: int, scene: Scene | None,
               goal: tuple[float, float] | None, success_radius: float, out: Path) -> str:
    """Start `python -m protocol.liveview` beside the run (stopped when `stack` closes); returns its URL."""
    require_foxglove("--live")
    from simhost.transport.launch import module_process

    args = ["--connect", endpoint, "--robot-id", robot_id, "--port", str(port), "--success-radius", str(success_radius)]
    if scene is not None:
        out.mkdir(parents=True, exist_ok=True)
        save_scene_json(scene, out / "scene.json")
        args += ["--scene-file", str((out / "scene.json").resolve())]
    if goal is not None:
        args += [f"--goal={goal[0]},{goal[1]}"]
    log_path = out / "live.log"
    proc = stack.enter_context(module_process("protocol.liveview", args, log_path=log_path))
    wait_ready(proc, log_path)
    return f"ws://127.0.0.1:{port}"


def hold_live(url: str, hold_s: float | None) -> None:
    """After the run, keep the live view (and the controller it listens through) up for `hold_s`
    seconds, or until Ctrl-C when None, so a viewer that joins late still finds the server."""
    if hold_s is not None and hold_s <= 0:
        return
    print(f"the run is over; live view still on {url}: "
          + (f"closing in {hold_s:g} s" if hold_s is not None else "Ctrl-C to stop"), flush=True)
    try:
        time.sleep(hold_s) if hold_s is not None else threading.Event().wait()
    except KeyboardInterrupt:
        pass


def wait_ready(proc, log_path: Path, timeout_s: float = 20.0) -> None:
    """Until the live view says it subscribed; SystemExit with its log when it died instead."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        text = log_path.read_text(errors="replace") if log_path.exists() else ""
        if READY in text:
            return
        if proc.poll() is not None:
            raise SystemExit(f"--live: the live view exited ({proc.returncode}):\n{text[-2000:]}")
        time.sleep(0.05)
    raise SystemExit(f"--live: the live view was not ready after {timeout_s:.0f} s (log: {log_path})")
