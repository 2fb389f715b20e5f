"""The conformance checker (`python -m protocol.body_check`) against the simulator host's body in
real time (it conforms), and against a deliberately broken body (every fault is reported).

Bounds here are generous (this machine is shared and loaded): the tests check that the checker
measures and reports, not the machine's timing; the strict figures come from the command."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import threading
import time
from pathlib import Path

import msgpack
import numpy as np

from protocol.codec import to_wire
from protocol.body_check import ConformanceChecker, BodyCheckSettings, format_report
from protocol.messages import EpisodeStart, Frame, TrialStart
from protocol.robot_link import LinkError, RobotLink, RobotLinkSettings
from protocol.transport import ZenohSettings
from tests.processes import new_endpoint

ROOT = Path(__file__).resolve().parents[2]
LENIENT = dict(rate_tolerance=0.3, max_jitter_ms=150.0, applied_bound_ms=600.0, deadman_bound_ms=700.0,
               wait_s=60.0)


def test_simulator_body_conforms_in_real_time(tmp_path: Path) -> None:
    endpoint = new_endpoint()
    body = subprocess.Popen(
        [sys.executable, "-m", "simhost", "--log-level", "WARNING", "run", "--motor", "velocity",
         "--timing", "realtime", "--connect", endpoint, "--trials", "1", "--frames", "900",
         "--out", str(tmp_path / "run")],
        cwd=ROOT, stdout=subprocess.DEVNULL, stderr=open(tmp_path / "body.log", "wb"))
    try:
        settings = BodyCheckSettings(zenoh=ZenohSettings(listen=(endpoint,)), seconds=4.5, check_deadman=True,
                                       deadman_window_s=1.5, policy="constant", linear=0.0, angular=0.6, **LENIENT)
        report = ConformanceChecker(settings).run()
    finally:
        body.wait(timeout=60)  # it ends its trial (aborted) once the checker, its controller, is gone
    text = format_report(report)
    assert report.ok, text
    checks = {c.name: c for c in report.checks}
    assert set(checks) == {"liveliness", "control", "messages", "seq", "frame_rate", "jitter", "applied_seq", "deadman"}
    assert checks["control"].figures["episode_start"] == 1 and checks["control"].figures["trial_start"] == 1
    assert 20 <= checks["frame_rate"].figures["fps"] <= 40
    assert checks["messages"].figures["invalid"] == 0
    assert checks["deadman"].figures["still_after_ms"] <= 700


def broken_body(endpoint: str, stop: threading.Event) -> None:
    """A body with faults: seq goes back and repeats with new content, applied_seq is never
    reported, every 25th frame is malformed (x is NaN), and it keeps moving whatever it is told."""
    settings = RobotLinkSettings(zenoh=ZenohSettings(connect=(endpoint,)), wait_controller_s=30.0, control_timeout_s=5.0)
    image = np.zeros((16, 16, 3), np.uint8).tobytes()
    with RobotLink(settings) as link:
        link.wait_for_controller()
        try:
            link.control(EpisodeStart(episode_id="broken", goal=(5.0, 0.0), success_radius=0.2, max_frames=1000,
                                      motor="velocity"))
            link.control(TrialStart(episode_id="broken", trial=1))
        except LinkError:
            return
        t0 = time.monotonic()
        for n in range(400):
            if stop.is_set() or not link.controller.present:
                return
            time.sleep(max(0.0, t0 + n / 30 - time.monotonic()))
            seq = n - 5 if n == 20 else n
            frame = Frame(seq=seq, t=n / 30, applied_seq=-1, image=image, w=16, h=16, encoding="rgb8",
                          x=0.01 * n, y=0.0, heading=0.0)
            wire = to_wire(frame)
            wire["collision"] = {"hit": False, "direction": 0.0, "force": 0.0}
            if n % 25 == 10:
                wire["x"] = math.nan
            if n == 40:
                wire["image"] = bytes(len(image))[:-1] + b"\x01"  # seq 40 again below, other bytes
                link.publish_payload(msgpack.packb({**wire, "seq": 39}, use_bin_type=True))
                continue
            link.publish_payload(msgpack.packb(wire, use_bin_type=True))


def test_broken_body_fails_with_every_fault_named(tmp_path: Path) -> None:
    endpoint = new_endpoint()
    stop = threading.Event()
    body = threading.Thread(target=broken_body, args=(endpoint, stop), daemon=True)
    body.start()
    try:
        out = subprocess.run(
            [sys.executable, "-m", "protocol.body_check", "--listen", endpoint, "--seconds", "3", "--wait", "60",
             "--check-deadman", "--deadman-window", "1", "--policy", "constant", "--linear", "0.5",
             "--rate-tolerance", "0.3", "--max-jitter-ms", "150", "--json", str(tmp_path / "report.json")],
            cwd=ROOT, timeout=120, capture_output=True, text=True)
    finally:
        stop.set()
        body.join(timeout=10)
    assert out.returncode == 1, out.stdout + out.stderr
    report = json.loads((tmp_path / "report.json").read_text())
    checks = {c["name"]: c for c in report["checks"]}
    assert not report["ok"]
    assert checks["liveliness"]["ok"] and checks["control"]["ok"], out.stdout
    assert not checks["messages"]["ok"] and any("x" in f and "finite" in f for f in checks["messages"]["failures"])
    seq_failures = " ".join(checks["seq"]["failures"])
    assert "went back from 19 to 15" in seq_failures and "repeated with different content" in seq_failures
    assert not checks["applied_seq"]["ok"] and "still reports applied_seq -1" in " ".join(checks["applied_seq"]["failures"])
    assert not checks["deadman"]["ok"] and "still changed" in checks["deadman"]["failures"][0]
    assert "DOES NOT CONFORM" in out.stdout
    # it declared no senses: said so, not failed for it
    assert report["senses"] is None and "senses       not declared" in out.stdout, out.stdout


def test_a_body_that_ends_inside_the_window_is_judged_on_its_run(tmp_path: Path) -> None:
    """The project's robot adapter (fake camera) ends after 90 frames (3 s) of a 10 s window: its
    token goes, and so does its command subscriber; the checker judges the 90 frames ("ended after
    N frames") instead of failing the body for leaving."""
    endpoint = new_endpoint()
    adapter = subprocess.Popen(
        [sys.executable, "deploy/robot_adapter.py", "--fake-camera", "--connect", endpoint, "--frames", "90",
         "--log-level", "WARNING"], cwd=ROOT, stdout=subprocess.DEVNULL, stderr=open(tmp_path / "adapter.log", "wb"))
    try:
        settings = BodyCheckSettings(zenoh=ZenohSettings(listen=(endpoint,)), seconds=10.0, **LENIENT)
        started = time.monotonic()
        report = ConformanceChecker(settings).run()
        took = time.monotonic() - started
    finally:
        adapter.wait(timeout=60)
    text = format_report(report)
    assert report.ok, text
    assert report.ended_after is not None and 80 <= report.ended_after <= 90, text
    assert f"ended after {report.ended_after} frames" in text
    checks = {c.name: c for c in report.checks}
    assert checks["liveliness"].figures["subscribes_cmd"] and checks["liveliness"].figures["vanished"] == 1
    assert took < 10.0  # it stopped when the body ended, not at the end of the window
    # the template declares its senses from its settings (deploy/robot_adapter.py RobotSettings)
    assert report.senses is not None and report.senses.pose == "odometry" and report.senses.bumpers == "kobuki"
    assert "senses       pose odometry, bumpers kobuki (3 zones, their centres), camera delay unknown" in text, text
    assert report.as_dict()["senses"] == {"pose": "odometry", "bumpers": "kobuki"}
