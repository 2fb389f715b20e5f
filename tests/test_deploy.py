"""deploy/: the Zenoh configs load (and stay off the network where they say loopback), the TLS
example works on loopback with throw-away certificates, the systemd unit has its limits, and the
adapter template imports without a camera and drives the real controller with a synthetic one."""

from __future__ import annotations

import configparser
import importlib.util
import json
import shutil
import subprocess
import sys
import threading
from pathlib import Path

import pytest
import zenoh

from protocol.body_check import ConformanceChecker, BodyCheckSettings, format_report
from protocol.transport import ZenohSettings, free_tcp_endpoint
from tests.processes import controller_process, new_endpoint, wait_until

ROOT = Path(__file__).resolve().parents[1]
DEPLOY = ROOT / "deploy"
CONFIGS = sorted(DEPLOY.rglob("*.json5"))

pytestmark = pytest.mark.processes  # starts the adapter and the controller as processes


def load_adapter():
    spec = importlib.util.spec_from_file_location("robot_adapter", DEPLOY / "robot_adapter.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("path", CONFIGS, ids=[p.name for p in CONFIGS])
def test_every_zenoh_config_loads_with_scouting_off(path: Path) -> None:
    config = zenoh.Config.from_json5(path.read_text())
    assert json.loads(config.get_json("scouting/multicast/enabled")) is False
    assert json.loads(config.get_json("scouting/gossip/enabled")) is False
    if path.name.startswith("loopback"):
        endpoints = json.loads(config.get_json("listen/endpoints")) + json.loads(config.get_json("connect/endpoints"))
        assert endpoints and all(e.startswith("tcp/127.0.0.1:") for e in endpoints), endpoints


def test_there_are_configs_for_lan_router_and_tls() -> None:
    names = {p.name for p in CONFIGS}
    assert {"loopback-controller.json5", "loopback-body.json5", "lan-robot-peer.json5", "lan-client-to-router.json5",
            "tls-robot.json5", "tls-workstation.json5"} <= names
    assert not list(DEPLOY.rglob("*.key")), "no private keys in the repository"


def test_the_lan_client_retries_its_router_as_the_partition_tests_do() -> None:
    """A client that lost its router tries again every 200 ms, as `router.client_config` (measured in
    docs/reliability.md: ≈ 0.1 s back after a router restart, against ≈ 1.0 s with the defaults)."""
    from simhost.transport.router import client_config

    config = zenoh.Config.from_json5((DEPLOY / "zenoh" / "lan-client-to-router.json5").read_text())
    ours = client_config()["connect"]["retry"]
    assert json.loads(config.get_json("connect/retry")) == ours


def _openssl(*args: str, cwd: Path) -> None:
    subprocess.run(["openssl", *args], cwd=cwd, check=True, capture_output=True, timeout=60)


@pytest.mark.skipif(shutil.which("openssl") is None, reason="needs the openssl command")
def test_tls_example_works_on_loopback_with_test_certificates(tmp_path: Path) -> None:
    ec = ["-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes"]
    _openssl("req", "-x509", *ec, "-keyout", "ca.key", "-out", "ca.pem", "-days", "1", "-subj", "/CN=mbcx TEST-ONLY CA",
             "-addext", "basicConstraints=critical,CA:TRUE", "-addext", "keyUsage=critical,keyCertSign,cRLSign",
             cwd=tmp_path)
    for name in ("robot", "workstation"):
        _openssl("req", *ec, "-keyout", f"{name}.key", "-out", f"{name}.csr", "-subj", f"/CN={name}", cwd=tmp_path)
        (tmp_path / f"{name}.ext").write_text("subjectAltName=IP:127.0.0.1,DNS:localhost\n"
                                              "basicConstraints=CA:FALSE\nextendedKeyUsage=serverAuth,clientAuth\n")
        _openssl("x509", "-req", "-in", f"{name}.csr", "-CA", "ca.pem", "-CAkey", "ca.key", "-CAcreateserial",
                 "-out", f"{name}.pem", "-days", "1", "-extfile", f"{name}.ext", cwd=tmp_path)
    port = free_tcp_endpoint().rsplit(":", 1)[1]

    def localised(name: str) -> zenoh.Config:
        text = (DEPLOY / "zenoh" / name).read_text()
        text = text.replace("192.168.1.10:7447", f"127.0.0.1:{port}").replace("/etc/mbcx/tls/", f"{tmp_path}/")
        return zenoh.Config.from_json5(text)

    received = threading.Event()
    with zenoh.open(localised("tls-robot.json5")) as robot:
        sub = robot.declare_subscriber("mbcx/robot0/tls-test", lambda s: received.set())
        with zenoh.open(localised("tls-workstation.json5")) as workstation:
            pub = workstation.declare_publisher("mbcx/robot0/tls-test")
            assert wait_until(lambda: pub.matching_status.matching, timeout=10), "no TLS link"
            pub.put(b"hello")
            assert received.wait(5)
        sub.undeclare()


def test_systemd_unit_restarts_limits_and_keeps_memory() -> None:
    unit = configparser.ConfigParser(strict=False, interpolation=None)
    unit.optionxform = str
    unit.read_string((DEPLOY / "mbcx-controller.service").read_text())
    service = unit["Service"]
    assert service["Restart"] == "on-failure"
    assert service["User"] and service["StateDirectory"] == "mbcx"
    assert "--memory /var/lib/mbcx/" in service["ExecStart"] and "-m controller" in service["ExecStart"]
    assert service["MemoryMax"].endswith("M") and service["CPUQuota"].endswith("%")
    assert unit["Install"]["WantedBy"] == "multi-user.target"


def test_adapter_imports_without_camera_or_simulator() -> None:
    code = ("import importlib.util, sys\n"
            f"spec = importlib.util.spec_from_file_location('robot_adapter', {str(DEPLOY / 'robot_adapter.py')!r})\n"
            "m = importlib.util.module_from_spec(spec); sys.modules[spec.name] = m; spec.loader.exec_module(m)\n"
            "print(' '.join(sorted({k.split('.')[0] for k in sys.modules})))")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True, timeout=60)
    roots = set(out.stdout.split())
    assert "protocol" in roots and not roots & {"simhost", "controller", "pybullet", "matplotlib", "cv2"}


def test_adapter_drives_the_controller_with_a_fake_camera(tmp_path: Path, capsys) -> None:
    adapter = load_adapter()
    endpoint = new_endpoint()
    with controller_process(endpoint, timing="realtime", log_path=tmp_path / "controller.log"):
        code = adapter.main(["--connect", endpoint, "--fake-camera", "--trials", "2", "--frames", "45",
                             "--goal", "1.0", "0.5", "--log-level", "WARNING", "--record", str(tmp_path / "robot.mcap")])
    assert code == 0
    results = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert len(results) == 2
    for r in results:
        assert r["frames"] == 45 or r["ended_by"] == "stop", r
        assert r["commands_applied"] >= 0.3 * r["frames"], r
        assert r["applied"] >= 0
    from protocol.recording import read_recording

    assert sum(1 for e in read_recording(tmp_path / "robot.mcap").entries if e.topic.endswith("/cmd")) > 0


def test_adapter_conforms(tmp_path: Path) -> None:
    adapter = load_adapter()
    endpoint = new_endpoint()
    stop = threading.Event()
    thread = threading.Thread(target=adapter.main, kwargs={"stop": stop, "argv": [
        "--connect", endpoint, "--fake-camera", "--frames", "600", "--goal", "50", "0", "--log-level", "ERROR"]},
        daemon=True)
    thread.start()
    try:
        settings = BodyCheckSettings(zenoh=ZenohSettings(listen=(endpoint,)), seconds=3.0, check_deadman=True,
                                       deadman_window_s=1.2, policy="constant", linear=0.0, angular=0.5,
                                       rate_tolerance=0.3, max_jitter_ms=150.0, applied_bound_ms=600.0,
                                       deadman_bound_ms=700.0)
        report = ConformanceChecker(settings).run()
    finally:
        stop.set()
        thread.join(timeout=10)
    assert report.ok, format_report(report)
    assert report.senses == adapter.RobotSettings().senses()  # declared with episode_start, reported
    assert f"senses       {adapter.RobotSettings().senses().describe()}" in format_report(report)
