"""A seeded generator of hostile payloads for the fuzz tests: random bytes, truncations, byte
flips, and structural mutations of valid messages (hostile values in every field, missing and
unknown fields, other versions and types, wrong image sizes). Only payloads that the codec
refuses are kept, each with the field its ProtocolError names, so a receiver's reject counts
can be compared with what was sent, kind by kind."""

from __future__ import annotations

import math
import random
from collections import Counter
from typing import Iterator

import msgpack

from protocol.codec import decode, to_wire
from protocol.errors import ProtocolError
from protocol.messages import Collision, Command, EpisodeStart, Frame, TrialEnd, TrialStart

HOSTILE = [
    math.nan, math.inf, -math.inf, -1, -(2**63), 2**63, 2**64 - 1, 1e308, -1e308, 0.5, 1.0, 0, 3, 1025,
    True, False, None, "", "x", "A" * 300, "é", b"", b"\x00\xff", [], [1, 2], [math.nan, 0.0], {}, {"a": 1},
]


def valid(kind: str, rng: random.Random) -> dict:
    """A valid wire map of `kind` ("frame", "command", "control")."""
    if kind == "frame":
        w, h = rng.choice([(4, 3), (8, 8), (16, 2)])
        enc = rng.choice(["rgb8", "mono8"])
        image = rng.randbytes(w * h * (3 if enc == "rgb8" else 1))
        hit = rng.random() < 0.5
        message = Frame(seq=rng.randrange(1000), t=rng.uniform(0, 100), applied_seq=-1, image=image, w=w, h=h,
                        encoding=enc, x=rng.uniform(-5, 5), y=rng.uniform(-5, 5), heading=rng.uniform(-3, 3),
                        collision=Collision(hit=hit, direction=rng.uniform(-3, 3) if hit else 0.0, force=0.0))
    elif kind == "command":
        if rng.random() < 0.5:
            message = Command(seq=rng.randrange(1000), mode="discrete", action=rng.choice(["forward", "left", "right", "stop"]))
        else:
            message = Command(seq=rng.randrange(1000), mode="velocity", linear=rng.uniform(-1, 1), angular=rng.uniform(-1, 1))
    else:
        message = rng.choice([
            EpisodeStart(episode_id="ep-fuzz", goal=(1.0, 2.0), success_radius=0.2, max_frames=50, motor="discrete",
                         agent={"variant": "A2"}),
            TrialStart(episode_id="ep-fuzz", trial=rng.randrange(1, 10)),
            TrialEnd(episode_id="ep-fuzz", trial=1, outcome="timeout", frames=3, path_length=1.5, collisions=0, spl=None),
        ])
    return to_wire(message)


def _mutate_map(wire: dict, rng: random.Random) -> object:
    wire = dict(wire)
    choice = rng.randrange(8)
    keys = list(wire)
    if choice == 0:  # a hostile value in any field
        wire[rng.choice(keys)] = rng.choice(HOSTILE)
    elif choice == 1:  # a field missing
        del wire[rng.choice(keys)]
    elif choice == 2:  # an unknown field
        wire[rng.choice(["extra", "Seq", "v2", "image_", ""])] = rng.choice(HOSTILE)
    elif choice == 3:  # another version
        wire["v"] = rng.choice([0, 2, -1, "1", 1.0, True, None, 2**40])
    elif choice == 4:  # another or unknown type
        wire["type"] = rng.choice(["frame", "command", "ack", "telemetry", "episode_start", "FRAME", "", 1, None])
        if rng.random() < 0.5:
            wire[rng.choice(keys)] = rng.choice(HOSTILE)
    elif choice == 5 and "collision" in wire:  # a hostile nested field
        collision = dict(wire["collision"])
        collision[rng.choice(["hit", "direction", "force", "extra"])] = rng.choice(HOSTILE)
        wire["collision"] = collision
    elif choice == 6 and "image" in wire:  # image and size disagree, or absurd sizes
        field = rng.choice(["w", "h", "image", "encoding"])
        wire[field] = {"w": rng.choice([0, -3, 1025, 2**31, wire["w"] + 1]), "h": rng.choice([0, -1, 4096, wire["h"] * 2]),
                       "image": wire["image"][: rng.randrange(len(wire["image"]))],
                       "encoding": rng.choice(["bgr8", "rgb16", "", 3])}[field]
    else:  # not a map at all
        return rng.choice([[wire.get("v"), wire.get("type")], 42, "frame", None, 1.5, b"\x01"])
    return wire


def candidates(kind: str, rng: random.Random) -> Iterator[bytes]:
    while True:
        r = rng.random()
        packed = msgpack.packb(valid(kind, rng), use_bin_type=True)
        if r < 0.15:
            yield rng.randbytes(rng.randrange(0, 64))
        elif r < 0.3:
            yield packed[: rng.randrange(1, len(packed))]
        elif r < 0.4:
            data = bytearray(packed)
            for _ in range(rng.randrange(1, 5)):
                i = rng.randrange(min(len(data), 48))
                data[i] = rng.randrange(256)
            yield bytes(data)
        elif r < 0.43:
            yield packed + rng.randbytes(rng.randrange(1, 8))  # trailing bytes
        else:
            yield msgpack.packb(_mutate_map(msgpack.unpackb(packed, raw=False), rng), use_bin_type=True)


def refused(payload: bytes, expected: type | tuple[type, ...]) -> str | None:
    """The field the codec names when refusing `payload`, or None if it is valid."""
    try:
        decode(payload, expected)
    except ProtocolError as exc:
        return exc.field
    return None


def hostile_payloads(kind: str, n: int, seed: int, expected) -> tuple[list[bytes], list[str]]:
    """`n` payloads of `kind` that the codec refuses, and the field named for each."""
    rng = random.Random(seed)
    payloads, fields = [], []
    for payload in candidates(kind, rng):
        field = refused(payload, expected)
        if field is not None:
            payloads.append(payload)
            fields.append(field)
            if len(payloads) == n:
                return payloads, fields
    raise AssertionError("unreachable")


def special_frames() -> dict[str, tuple[bytes, str]]:
    """Named hostile frames of issue 6, with the field each must be refused for."""
    good = to_wire(Frame(seq=5, t=1.0, applied_seq=4, image=bytes(64 * 64 * 3), w=64, h=64, encoding="rgb8",
                         x=1.0, y=2.0, heading=0.5, collision=Collision(hit=False)))

    def variant(**changes) -> bytes:
        wire = dict(good)
        for key, value in changes.items():
            if value is _DELETE:
                del wire[key]
            else:
                wire[key] = value
        return msgpack.packb(wire, use_bin_type=True)

    big = 1024 * 1024 * 3
    cases = {
        "NaN x": (variant(x=math.nan), "x"),
        "inf heading": (variant(heading=math.inf), "heading"),
        "-inf t": (variant(t=-math.inf), "t"),
        "NaN collision direction": (variant(collision={"hit": True, "direction": math.nan, "force": 0.0}),
                                    "collision.direction"),
        "huge image, over the payload limit": (variant(w=1024, h=1024, image=bytes(big + 1024 * 1024 + 1)), "<payload>"),
        "huge image, wrong size": (variant(w=1024, h=1024, image=bytes(big - 1)), "image"),
        "image larger than its size": (variant(image=bytes(64 * 64 * 3 + 1)), "image"),
        "side over 1024 px": (variant(w=2048, h=1, image=bytes(2048 * 3)), "w"),
        "negative width": (variant(w=-64), "w"),
        "negative seq": (variant(seq=-1), "seq"),
        "seq over 2^63-1": (variant(seq=2**63), "seq"),
        "seq as a string": (variant(seq="5"), "seq"),
        "seq as a float": (variant(seq=5.0), "seq"),
        "seq as a bool": (variant(seq=True), "seq"),
        "image as a string": (variant(image="abc"), "image"),
        "unknown version 2": (variant(v=2), "v"),
        "version missing": (variant(v=_DELETE), "v"),
        "unknown type": (variant(type="frame2"), "type"),
        "a command on the frame key": (msgpack.packb(to_wire(Command(seq=1, mode="discrete", action="stop"))), "type"),
        "unknown field": (variant(extra=1), "extra"),
        "collision missing": (variant(collision=_DELETE), "collision"),
        "encoding bgr8": (variant(encoding="bgr8"), "encoding"),
        "position beyond 1e6 m": (variant(y=1e7), "y"),
    }
    for name, (payload, field) in cases.items():
        assert refused(payload, Frame) == field, (name, refused(payload, Frame), field)
    return cases


_DELETE = object()


def by_kind(source: str, fields: list[str]) -> Counter:
    return Counter(f"{source}:{f}" for f in fields)
