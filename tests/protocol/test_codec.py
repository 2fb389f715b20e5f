"""Protocol v1: round trips, field validation naming the field, and fuzzing with hypothesis."""

from __future__ import annotations

import math

import msgpack
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from protocol.codec import decode, encode, from_wire, to_wire
from protocol.declared_senses import DeclaredSenses
from protocol.errors import ProtocolError
from protocol.messages import (
    Ack,
    Collision,
    Command,
    Consolidation,
    EpisodeStart,
    Frame,
    Telemetry,
    TrialEnd,
    TrialStart,
)
from tests.examples import examples


def make_frame(**overrides) -> Frame:
    base = dict(
        seq=7, t=0.25, applied_seq=6, image=bytes(range(48)), w=4, h=4, encoding="rgb8",
        x=1.5, y=-2.0, heading=0.5, collision=Collision(hit=True, direction=-1.0, force=3.0),
    )
    base.update(overrides)
    return Frame(**base)


EXAMPLES = [
    make_frame(),
    make_frame(encoding="mono8", image=bytes(16), collision=Collision(hit=False)),
    Command(seq=3, mode="velocity", linear=0.5, angular=-1.0, compute_us=120),
    Command(seq=3, mode="velocity", action="stop"),
    Command(seq=4, mode="discrete", action="left"),
    EpisodeStart(episode_id="ep-1", goal=(3.0, -1.0), success_radius=0.2, max_frames=500, motor="discrete"),
    EpisodeStart(episode_id="ep-2", goal=(0.0, 0.0), success_radius=0.2, max_frames=500, motor="velocity",
                 agent={"variant": "A2", "seed": 3, "alpha": 1.0}, resume=True),
    EpisodeStart(episode_id="ep-3", goal=(1.0, 2.0), success_radius=0.2, max_frames=900, motor="velocity",
                 senses=DeclaredSenses(pose="odometry", heading="gyro", bumpers="create3", camera_delay_frames=2)),
    EpisodeStart(episode_id="ep-4", goal=(1.0, 2.0), success_radius=0.2, max_frames=900, motor="discrete",
                 senses=DeclaredSenses(pose="truth")),
    TrialStart(episode_id="ep-1", trial=1),
    TrialEnd(episode_id="ep-1", trial=2, outcome="timeout", frames=500, path_length=12.5, collisions=4),
    TrialEnd(episode_id="ep-1", trial=2, outcome="success", frames=90, path_length=5.0, collisions=0,
             spl=0.8, reason="stop within 0.2 m"),
    Ack(request="trial_end", ok=True, episode_id="ep-1", trial=2,
        consolidation=Consolidation(True, True, False, 3, 1, "ab" * 32)),
    Ack(request="episode_start", ok=False, episode_id="ep-1", error="agent.variant: expected ..."),
    Telemetry(seq=1, step_us=450, z_left=1.0, z_right=0.5, phi=1.57, mode="goal",
              frames_replaced=0, overruns=0, rejected=2),
    Telemetry(seq=9, step_us=450, z_left=0.2, z_right=1.0, phi=-1.0, mode="escape",
              frames_replaced=0, overruns=0, rejected=0, trial=3, dan_left=True, dan_right=False),
]


def test_telemetry_optional_fields_default_when_absent_and_are_checked() -> None:
    """`trial`, `dan_left`, `dan_right` were added within v1: an older controller's telemetry
    (without them) still decodes, with the defaults; present, they are held to their types."""
    full = Telemetry(seq=1, step_us=5, z_left=1.0, z_right=1.0, phi=0.0, mode="goal", frames_replaced=0,
                     overruns=0, rejected=0, trial=2, dan_left=True, dan_right=True)
    old = wire_with(full, trial=..., dan_left=..., dan_right=...)
    assert decode(old, Telemetry) == Telemetry(seq=1, step_us=5, z_left=1.0, z_right=1.0, phi=0.0, mode="goal",
                                               frames_replaced=0, overruns=0, rejected=0)
    with pytest.raises(ProtocolError, match="dan_left.*true or false"):
        decode(wire_with(full, dan_left=1), Telemetry)
    with pytest.raises(ProtocolError, match="trial.*0 <= value"):
        decode(wire_with(full, trial=-1), Telemetry)


@pytest.mark.parametrize("message", EXAMPLES, ids=lambda m: type(m).__name__)
def test_round_trip(message) -> None:
    assert decode(encode(message)) == message
    assert decode(encode(message), type(message)) == message


def wire_with(message, **changes) -> bytes:
    raw = to_wire(message)
    for key, value in changes.items():
        if "." in key:
            outer, inner = key.split(".")
            raw[outer] = dict(raw[outer], **{inner: value})
        elif value is ...:
            raw.pop(key)
        else:
            raw[key] = value
    return msgpack.packb(raw, use_bin_type=True)


@pytest.mark.parametrize(
    "changes, field, words",
    [
        ({"image": bytes(47)}, "image", "expected 48 bytes"),
        ({"w": 0}, "w", "1 <= value"),
        ({"w": -3}, "w", "1 <= value"),
        ({"h": 5000}, "h", "<= 1024"),
        ({"x": math.nan}, "x", "finite"),
        ({"y": math.inf}, "y", "finite"),
        ({"heading": 4.0}, "heading", "<="),
        ({"seq": -1}, "seq", "0 <= value"),
        ({"seq": 1.0}, "seq", "integer"),
        ({"seq": True}, "seq", "integer"),
        ({"encoding": "bgr8"}, "encoding", "rgb8, mono8"),
        ({"image": "text"}, "image", "binary"),
        ({"collision.hit": 1}, "collision.hit", "true or false"),
        ({"collision.direction": math.nan}, "collision.direction", "finite"),
        ({"collision.force": -1.0}, "collision.force", "0.0 <= value"),
        ({"t": ...}, "t", "missing"),
        ({"extra": 1}, "extra", "unknown field"),
        ({"v": 2}, "v", "version 1"),
        ({"v": ...}, "v", "version 1"),
        ({"type": "frames"}, "type", "expected one of"),
    ],
)
def test_bad_frame_names_field(changes, field, words) -> None:
    with pytest.raises(ProtocolError, match=words) as info:
        decode(wire_with(make_frame(), **changes))
    assert info.value.field == field


def test_wrong_message_type_for_key() -> None:
    with pytest.raises(ProtocolError, match="expected frame here") as info:
        decode(encode(EXAMPLES[2]), Frame)
    assert info.value.field == "type"


@pytest.mark.parametrize(
    "message, field",
    [
        (Command(seq=1, mode="discrete"), "action"),
        (Command(seq=1, mode="discrete", action="left", linear=0.3), "linear"),
        (Command(seq=1, mode="velocity", action="left"), "action"),
        (Command(seq=1, mode="velocity", linear=1.5), "linear"),
        (EpisodeStart(episode_id="", goal=(0, 0), success_radius=0.2, max_frames=5, motor="discrete"), "episode_id"),
        (EpisodeStart(episode_id="e", goal=(0, math.nan), success_radius=0.2, max_frames=5, motor="discrete"), "goal[1]"),
        (EpisodeStart(episode_id="e", goal=(0, 0), success_radius=0.0, max_frames=5, motor="discrete"), "success_radius"),
        (EpisodeStart(episode_id="e", goal=(0, 0), success_radius=0.2, max_frames=5, motor="legs"), "motor"),
        (EpisodeStart(episode_id="e", goal=(0, 0), success_radius=0.2, max_frames=5, motor="discrete",
                      agent={"alpha": math.inf}), "agent.alpha"),
        (TrialStart(episode_id="e", trial=0), "trial"),
        (TrialEnd(episode_id="e", trial=1, outcome="won", frames=1, path_length=0, collisions=0), "outcome"),
        (TrialEnd(episode_id="e", trial=1, outcome="success", frames=1, path_length=0, collisions=0, spl=1.5), "spl"),
    ],
)
def test_encode_refuses_invalid(message, field) -> None:
    with pytest.raises(ProtocolError) as info:
        encode(message)
    assert info.value.field == field


@pytest.mark.parametrize("payload", [b"", b"\xc1", b"\x93\x01\x02\x03", b"\x81\x01\x02", b"\xff" * 10,
                                     msgpack.packb({"v": 1}) + b"\x00", msgpack.packb([1, 2])])
def test_garbage_payloads(payload: bytes) -> None:
    with pytest.raises(ProtocolError):
        decode(payload)


def test_oversized_payload_refused_before_parsing() -> None:
    with pytest.raises(ProtocolError, match="at most") as info:
        decode(bytes(5 * 1024 * 1024))
    assert info.value.field == "<payload>"


msgpack_values = st.recursive(
    st.none() | st.booleans() | st.integers(-(2**63), 2**64 - 1) | st.floats() | st.text(max_size=20)
    | st.binary(max_size=64),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=12), inner, max_size=6),
    max_leaves=20,
)
FIELD_NAMES = ["v", "type", "seq", "t", "applied_seq", "image", "w", "h", "encoding", "x", "y", "heading",
               "collision", "mode", "linear", "angular", "action", "compute_us", "episode_id", "goal",
               "success_radius", "max_frames", "motor", "agent", "trial", "outcome", "frames",
               "path_length", "collisions", "spl", "reason", "resume"]


@settings(max_examples=examples(3000), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.binary(max_size=200))
def test_fuzz_random_bytes_only_protocol_error(payload: bytes) -> None:
    try:
        decode(payload)
    except ProtocolError:
        pass


@settings(max_examples=examples(3000), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.sampled_from(EXAMPLES),
    st.dictionaries(st.sampled_from(FIELD_NAMES), msgpack_values, min_size=1, max_size=4),
)
def test_fuzz_mutated_messages_only_protocol_error(message, mutation: dict) -> None:
    raw = to_wire(message)
    raw.update(mutation)
    try:
        decoded = from_wire(raw)
    except ProtocolError:
        return
    # What passes validation must survive a round trip unchanged.
    assert decode(encode(decoded)) == decoded


@settings(max_examples=examples(1500), deadline=None)
@given(st.sampled_from(EXAMPLES), st.data())
def test_fuzz_bit_flips_only_protocol_error(message, data) -> None:
    payload = bytearray(encode(message))
    for _ in range(data.draw(st.integers(1, 4))):
        i = data.draw(st.integers(0, len(payload) - 1))
        payload[i] ^= 1 << data.draw(st.integers(0, 7))
    try:
        decode(bytes(payload))
    except ProtocolError:
        pass
