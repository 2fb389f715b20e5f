"""The small guards the reliability work added: file-based Zenoh configs stay off the network
unless a deployment opts in, hostile field names stay printable, and reject kinds are bounded."""

from __future__ import annotations

import logging
from pathlib import Path

import msgpack
import pytest

from protocol.rejects import MAX_KINDS, OTHER, RejectCounter
from protocol.codec import decode
from protocol.errors import ProtocolError
from protocol.transport import ZenohSettings, make_config
from tests.reliability.helpers import ROOT

SCOUTING_OFF = 'scouting: { multicast: { enabled: false }, gossip: { enabled: false } },'


def _file(tmp_path: Path, body: str) -> str:
    path = tmp_path / "z.json5"
    path.write_text("{ mode: \"peer\", " + body + " }")
    return str(path)


@pytest.mark.parametrize("body, words", [
    ('listen: { endpoints: [] }', r"scouting/multicast/enabled: expected false"),
    ('scouting: { multicast: { enabled: false } }, listen: { endpoints: [] }', r"scouting/gossip/enabled: expected false"),
    ('scouting: { multicast: { enabled: true }, gossip: { enabled: false } }, listen: { endpoints: [] }', "multicast"),
    (SCOUTING_OFF, r"listen/endpoints: .*tcp/\[::\]:0.* not on loopback"),  # Zenoh's default listens everywhere
    (SCOUTING_OFF + ' listen: { endpoints: ["tcp/0.0.0.0:7447"] }', r"listen/endpoints: .*0\.0\.0\.0"),
    (SCOUTING_OFF + ' listen: { endpoints: [] }, connect: { endpoints: ["tcp/10.0.0.2:7447"] }', r"connect/endpoints"),
])
def test_file_config_that_would_reach_the_network_is_refused(tmp_path: Path, body: str, words: str) -> None:
    path = _file(tmp_path, body)
    with pytest.raises(ValueError, match=words):
        make_config(ZenohSettings(config_file=path))
    make_config(ZenohSettings(config_file=path, allow_remote=True))  # a deployment may opt in


def test_file_config_on_loopback_is_accepted_and_endpoints_added(tmp_path: Path) -> None:
    path = _file(tmp_path, SCOUTING_OFF + ' listen: { endpoints: [] }')
    config = make_config(ZenohSettings(config_file=path, connect=("tcp/127.0.0.1:1234",)))
    assert '"tcp/127.0.0.1:1234"' in config.get_json("connect/endpoints")
    # An explicit loopback listen endpoint replaces Zenoh's default one.
    make_config(ZenohSettings(config_file=_file(tmp_path, SCOUTING_OFF), listen=("tcp/127.0.0.1:1235",)))


@pytest.mark.parametrize("name", ["controller", "body", "observer"])
def test_shipped_security_configs_load(name: str) -> None:
    make_config(ZenohSettings(config_file=str(ROOT / "deploy/security/loopback" / f"{name}.json5")))
    lan = str(ROOT / "deploy/security/lan" / f"{name}.json5")
    with pytest.raises(ValueError, match="not on loopback"):
        make_config(ZenohSettings(config_file=lan))
    make_config(ZenohSettings(config_file=lan, allow_remote=True))


@pytest.mark.parametrize("key", ["\nFAKE LOG LINE", "\x1b[31mred", "k" * 500, b"bytes-key"])
def test_hostile_field_names_are_shown_printable(key) -> None:
    payload = msgpack.packb({"v": 1, "type": "trial_start", "episode_id": "e", "trial": 1, key: 0}, use_bin_type=True)
    with pytest.raises(ProtocolError) as info:
        decode(payload)
    assert info.value.field.isprintable() and len(info.value.field) <= 80


def test_agent_setting_names_are_shown_printable() -> None:
    wire = {"v": 1, "type": "episode_start", "episode_id": "e", "goal": [0.0, 0.0], "success_radius": 0.2,
            "max_frames": 5, "motor": "discrete", "agent": {"bad\nname": [1]}}
    with pytest.raises(ProtocolError) as info:
        decode(msgpack.packb(wire, use_bin_type=True))
    assert info.value.field.startswith("agent.") and info.value.field.isprintable()


def test_reject_kinds_are_bounded(caplog) -> None:
    caplog.set_level(logging.WARNING)
    counter = RejectCounter(logging.getLogger("test.rejects"))
    for i in range(10 * MAX_KINDS):
        counter.reject("frame", f"made-up-{i}", "unknown field")
    counter.reject("control", "type", "x")
    counts = counter.as_dict()
    assert len([k for k in counts if k.startswith("frame:")]) == MAX_KINDS + 1
    assert counts[f"frame:{OTHER}"] == 9 * MAX_KINDS and counter.total == 10 * MAX_KINDS + 1
    assert counts["control:type"] == 1, "each source has its own budget"
    assert len(caplog.records) == MAX_KINDS + 2
