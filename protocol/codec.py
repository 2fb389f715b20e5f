"""msgpack encoding and strict validation of protocol v1 messages.

Decoding checks every field (presence, type, size, range, finiteness, image size) and raises a
single `ProtocolError` naming the field. Unknown fields are refused: v1 is a closed schema, and
a new field means a new version. Inside the processes, decoded messages are then trusted.
"""

from __future__ import annotations

import math
import types
from collections.abc import Mapping
from dataclasses import fields
from typing import Any, Callable, TypeVar

import msgpack

from protocol.declared_senses import DeclaredSenses, SensesError
from protocol.errors import ProtocolError
from protocol.motors import COMMAND_MODES, DISCRETE_MODE, MOTORS
from protocol.messages import (
    CHANNELS,
    MAX_IMAGE_SIDE,
    MESSAGE_TYPES,
    PROTOCOL_VERSION,
    Ack,
    Collision,
    Command,
    Consolidation,
    EpisodeStart,
    Frame,
    Message,
    Telemetry,
    TrialEnd,
    TrialStart,
)

MAX_SEQ = 2**63 - 1
MAX_COORD = 1e6  # [m] odometry beyond a thousand kilometres is a fault, not a position
MAX_PAYLOAD = 4 * 1024 * 1024  # [bytes] largest encoded message accepted (a 1024² RGB frame fits)
MAX_TEXT = 1024
PI_TOLERANCE = 1e-6  # headings computed as atan2 in float32 may exceed π by rounding

T = TypeVar("T")
Check = Callable[[str, Any], Any]


# --- field checks: each takes (field name, value) and returns the value to store ---------------


def _integer(lo: int, hi: int) -> Check:
    def check(name: str, value: Any) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ProtocolError(name, f"expected an integer, got {type(value).__name__}")
        if not lo <= value <= hi:
            raise ProtocolError(name, f"expected {lo} <= value <= {hi}, got {value}")
        return value

    return check


def _real(lo: float, hi: float) -> Check:
    def check(name: str, value: Any) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ProtocolError(name, f"expected a number, got {type(value).__name__}")
        value = float(value)
        if not math.isfinite(value):
            raise ProtocolError(name, f"expected a finite number, got {value}")
        if not lo <= value <= hi:
            raise ProtocolError(name, f"expected {lo} <= value <= {hi}, got {value}")
        return value

    return check


def _boolean(name: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise ProtocolError(name, f"expected true or false, got {type(value).__name__}")
    return value


def _text(max_len: int, min_len: int = 0) -> Check:
    def check(name: str, value: Any) -> str:
        if not isinstance(value, str):
            raise ProtocolError(name, f"expected a string, got {type(value).__name__}")
        if not min_len <= len(value) <= max_len:
            raise ProtocolError(name, f"expected {min_len}..{max_len} characters, got {len(value)}")
        return value

    return check


def _choice(*options: str) -> Check:
    def check(name: str, value: Any) -> str:
        if value not in options or not isinstance(value, str):
            raise ProtocolError(name, f"expected one of {', '.join(options)}, got {value!r}")
        return value

    return check


def _optional(inner: Check) -> Check:
    def check(name: str, value: Any) -> Any:
        return None if value is None else inner(name, value)

    return check


def _raw_bytes(name: str, value: Any) -> bytes:
    if not isinstance(value, (bytes, bytearray, memoryview)):
        raise ProtocolError(name, f"expected binary data, got {type(value).__name__}")
    return bytes(value)


def _point(name: str, value: Any) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ProtocolError(name, "expected [x, y]")
    coord = _real(-MAX_COORD, MAX_COORD)
    return (coord(f"{name}[0]", value[0]), coord(f"{name}[1]", value[1]))


def _settings_map(name: str, value: Any) -> dict | None:
    """Agent settings travel as a flat map of names to scalars; the controller validates meaning."""
    if value is None:
        return None
    if not isinstance(value, dict) or len(value) > 64:
        raise ProtocolError(name, "expected a map of at most 64 settings")
    for key, item in value.items():
        if not isinstance(key, str) or not 0 < len(key) <= 64:
            raise ProtocolError(name, f"expected setting names as strings, got {key!r}")
        if item is not None and not isinstance(item, (bool, int, float, str)):
            raise ProtocolError(f"{name}.{_shown(key)}", f"expected a scalar, got {type(item).__name__}")
        if isinstance(item, float) and not math.isfinite(item):
            raise ProtocolError(f"{name}.{_shown(key)}", f"expected a finite number, got {item}")
        if isinstance(item, str) and len(item) > 64:
            raise ProtocolError(f"{name}.{_shown(key)}", "expected at most 64 characters")
    return dict(value)


def _nested(cls: type, schema: dict[str, tuple[Check, bool]]) -> Check:
    def check(name: str, value: Any) -> Any:
        if not isinstance(value, dict):
            raise ProtocolError(name, f"expected a map, got {type(value).__name__}")
        return cls(**_fields_of(value, schema, prefix=f"{name}."))

    return check


def _declared_senses(name: str, value: Any) -> DeclaredSenses:
    """A body's declared senses (protocol/declared_senses.py): a map of known entries."""
    try:
        return DeclaredSenses.from_map(value)
    except SensesError as exc:
        raise ProtocolError(name if exc.field == "<map>" else f"{name}.{exc.field}", exc.problem) from None


def _heading() -> Check:
    return _real(-math.pi - PI_TOLERANCE, math.pi + PI_TOLERANCE)


def _motor_kind(name: str, value: Any) -> str:
    """A motor kind this process knows (`protocol.motors`: registered, not a fixed list)."""
    if not isinstance(value, str) or value not in MOTORS:
        raise ProtocolError(name, f"expected one of {', '.join(MOTORS.names())}, got {value!r}")
    return value


# --- schemas: field name -> (check, required) ------------------------------------------------

SEQ = _integer(0, MAX_SEQ)
COORD = _real(-MAX_COORD, MAX_COORD)
UNIT = _real(-1.0, 1.0)
COUNT = _integer(0, 10**7)
TRIAL = _integer(1, 10**6)
EPISODE_ID = _text(256, min_len=1)

COLLISION_SCHEMA: dict[str, tuple[Check, bool]] = {
    "hit": (_boolean, True),
    "direction": (_heading(), True),
    "force": (_real(0.0, 1e9), True),
}
CONSOLIDATION_SCHEMA: dict[str, tuple[Check, bool]] = {
    "consolidated": (_boolean, True),
    "ltm_changed": (_boolean, True),
    "learning_finished": (_boolean, True),
    "views_learned_left": (COUNT, True),
    "views_learned_right": (COUNT, True),
    "memory_checksum": (_text(128), True),
}

SCHEMAS: dict[type, dict[str, tuple[Check, bool]]] = {
    Frame: {
        "seq": (SEQ, True),
        "t": (_real(0.0, 1e12), True),
        "applied_seq": (_integer(-1, MAX_SEQ), True),
        "image": (_raw_bytes, True),
        "w": (_integer(1, MAX_IMAGE_SIDE), True),
        "h": (_integer(1, MAX_IMAGE_SIDE), True),
        "encoding": (_choice(*CHANNELS), True),
        "x": (COORD, True),
        "y": (COORD, True),
        "heading": (_heading(), True),
        "collision": (_nested(Collision, COLLISION_SCHEMA), True),
    },
    Command: {
        "seq": (SEQ, True),
        "mode": (_choice(*COMMAND_MODES), True),
        "linear": (UNIT, True),
        "angular": (UNIT, True),
        "action": (_optional(_choice("forward", "left", "right", "stop")), True),
        "compute_us": (_integer(0, 10**9), True),
    },
    EpisodeStart: {
        "episode_id": (EPISODE_ID, True),
        "goal": (_point, True),
        "success_radius": (_real(1e-6, 100.0), True),
        "max_frames": (_integer(1, 10**7), True),
        "motor": (_motor_kind, True),
        "agent": (_settings_map, False),
        "resume": (_boolean, False),
        "senses": (_optional(_declared_senses), False),  # optional within v1: left out when not declared
    },
    TrialStart: {"episode_id": (EPISODE_ID, True), "trial": (TRIAL, True)},
    TrialEnd: {
        "episode_id": (EPISODE_ID, True),
        "trial": (TRIAL, True),
        "outcome": (_choice("success", "timeout", "aborted"), True),
        "frames": (COUNT, True),
        "path_length": (_real(0.0, 1e7), True),
        "collisions": (COUNT, True),
        "spl": (_optional(_real(0.0, 1.0)), False),
        "reason": (_text(MAX_TEXT), False),
    },
    Ack: {
        "request": (_choice("episode_start", "trial_start", "trial_end"), True),
        "ok": (_boolean, True),
        "episode_id": (_text(256), True),
        "trial": (_integer(0, 10**6), True),
        "error": (_text(MAX_TEXT), True),
        "consolidation": (_optional(_nested(Consolidation, CONSOLIDATION_SCHEMA)), False),
        "agent": (_settings_map, False),  # optional within v1: an older controller omits it
    },
    Telemetry: {
        "seq": (SEQ, True),
        "step_us": (_integer(0, 10**9), True),
        "z_left": (_real(0.0, 1.0), True),
        "z_right": (_real(0.0, 1.0), True),
        "phi": (_heading(), True),
        "mode": (_choice("goal", "escape", "stop", "idle"), True),
        "frames_replaced": (_integer(0, MAX_SEQ), True),
        "overruns": (_integer(0, MAX_SEQ), True),
        "rejected": (_integer(0, MAX_SEQ), True),
        # Optional (added within v1; telemetry is optional to consume, and an older controller omits them):
        "trial": (_integer(0, 10**6), False),
        "dan_left": (_boolean, False),
        "dan_right": (_boolean, False),
        "profile": (_text(32), False),
    },
}
TYPE_NAMES: dict[str, type] = {name: cls for cls, name in MESSAGE_TYPES.items()}


def _shown(name: Any) -> str:
    """A field name from the wire as it may appear in an error, a log line or a counter key:
    as is when a short printable str, else its repr cut to 64 characters (no control characters
    reach a log from a hostile key)."""
    if isinstance(name, str) and len(name) <= 64 and name.isprintable():
        return name
    return repr(name[:64] if isinstance(name, (str, bytes)) else name)[:80]


def _fields_of(raw: dict, schema: dict[str, tuple[Check, bool]], prefix: str = "") -> dict:
    unknown = [k for k in raw if k not in schema]
    if unknown:
        raise ProtocolError(f"{prefix}{_shown(unknown[0])}", "unknown field in protocol v1")
    values = {}
    for name, (check, required) in schema.items():
        if name not in raw:
            if required:
                raise ProtocolError(f"{prefix}{name}", "missing")
            continue
        values[name] = check(f"{prefix}{name}", raw[name])
    return values


def _check_frame_image(frame: Frame) -> None:
    expected = frame.w * frame.h * CHANNELS[frame.encoding]
    if len(frame.image) != expected:
        raise ProtocolError(
            "image",
            f"expected {expected} bytes (w={frame.w} x h={frame.h} x {CHANNELS[frame.encoding]}"
            f" channels for {frame.encoding}), got {len(frame.image)}",
        )


def _check_command(command: Command) -> None:
    if command.mode == DISCRETE_MODE:
        if command.action is None:
            raise ProtocolError("action", "required in discrete mode")
        if command.linear != 0.0 or command.angular != 0.0:
            raise ProtocolError("linear", "must be 0 in discrete mode (use action)")
    elif command.action not in (None, "stop"):
        raise ProtocolError("action", f"velocity mode allows only null or 'stop', got {command.action!r}")


POST_CHECKS: dict[type, Callable[[Any], None]] = {Frame: _check_frame_image, Command: _check_command}

# Each message type's field names in declaration order, taken once: `dataclasses.fields()` per
# message leaves one tuple a call in CPython's tuple free lists (built with 10 slots, then
# shrunk), which only a full collection empties, so a long-running controller's heap would grow
# (docs/long-runs.md, "The heap").
_FIELD_NAMES: Mapping[type, tuple[str, ...]] = types.MappingProxyType(
    {cls: tuple(f.name for f in fields(cls)) for cls in (*MESSAGE_TYPES, Collision, Consolidation)})


# Fields added within v1 that a body sends only when it has them, so that what it sends without
# them is byte for byte what it sent before they existed (recordings, older controllers).
_LEFT_OUT_WHEN_NONE = frozenset({"senses"})


# --- public API ------------------------------------------------------------------------------


def to_wire(message: Message) -> dict:
    """The msgpack-ready map of a message, with `v` and `type`."""
    out: dict[str, Any] = {"v": PROTOCOL_VERSION, "type": MESSAGE_TYPES[type(message)]}
    for name in _FIELD_NAMES[type(message)]:
        value = getattr(message, name)
        if isinstance(value, (Collision, Consolidation)):
            value = {inner: getattr(value, inner) for inner in _FIELD_NAMES[type(value)]}
        elif isinstance(value, DeclaredSenses):
            value = value.as_map()
        elif value is None and name in _LEFT_OUT_WHEN_NONE:
            continue
        elif isinstance(value, tuple):
            value = list(value)
        out[name] = value
    return out


def encode(message: Message) -> bytes:
    """Message -> msgpack bytes. Validates first, so a process never sends what it would refuse."""
    wire = to_wire(message)
    from_wire(wire, type(message))
    return msgpack.packb(wire, use_bin_type=True)


def from_wire(raw: Any, expected: type[T] | tuple[type, ...] | None = None) -> T:
    """Validate a decoded map and build its message. `expected` limits which types are accepted."""
    if not isinstance(raw, dict):
        raise ProtocolError("<payload>", f"expected a map, got {type(raw).__name__}")
    version = raw.get("v")
    if version != PROTOCOL_VERSION or isinstance(version, bool):
        raise ProtocolError("v", f"expected protocol version {PROTOCOL_VERSION}, got {version!r}")
    type_name = raw.get("type")
    cls = TYPE_NAMES.get(type_name) if isinstance(type_name, str) else None
    if cls is None:
        raise ProtocolError("type", f"expected one of {', '.join(TYPE_NAMES)}, got {type_name!r}")
    allowed = expected if isinstance(expected, tuple) else (expected,) if expected else None
    if allowed and cls not in allowed:
        names = ", ".join(MESSAGE_TYPES[c] for c in allowed)
        raise ProtocolError("type", f"expected {names} here, got {type_name!r}")
    body = {k: v for k, v in raw.items() if k not in ("v", "type")}
    message = cls(**_fields_of(body, SCHEMAS[cls]))
    if cls in POST_CHECKS:
        POST_CHECKS[cls](message)
    return message


def decode(payload: bytes | bytearray | memoryview, expected: type[T] | tuple[type, ...] | None = None) -> T:
    """msgpack bytes -> validated message, or `ProtocolError` naming the field."""
    if len(payload) > MAX_PAYLOAD:
        raise ProtocolError("<payload>", f"expected at most {MAX_PAYLOAD} bytes, got {len(payload)}")
    try:
        raw = msgpack.unpackb(
            payload,
            raw=False,
            strict_map_key=True,
            max_str_len=MAX_TEXT * 4,
            max_bin_len=MAX_PAYLOAD,
            max_array_len=64,
            max_map_len=64,
            max_ext_len=0,
        )
    except (ValueError, msgpack.UnpackException) as exc:  # ExtraData, FormatError, StackError, limits
        raise ProtocolError("<payload>", f"not a msgpack message ({type(exc).__name__}: {exc})") from None
    return from_wire(raw, expected)
