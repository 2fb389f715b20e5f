"""Recording protocol traffic to MCAP (https://mcap.dev), the log format Foxglove and ROS 2 tools
open; written with the `mcap` package, no ROS.

Layout of a recording (one robot_id):

| channel topic | message encoding | schema (jsonschema) | what |
|---|---|---|---|
| `<ns>/frame` | `msgpack` | `mbcx.frame` | every frame published (resends too, same seq) |
| `<ns>/cmd` | `msgpack` | `mbcx.command` | every command received (malformed ones too) |
| `<ns>/control` | `msgpack` | `mbcx.control` | control requests and their `ack` replies (the `type` field tells) |
| `<ns>/telemetry` | `msgpack` | `mbcx.telemetry` | the controller's telemetry, when subscribed |

Payloads are the wire bytes as they were (docs/protocol.md §2), so a replay feeds exactly what the
controller saw. A recorder may carry more channels beside these (`extra_channels`, filled with
`put`): `simhost/viz/recording.py` adds the Foxglove channels that viewers decode natively. `log_time` is the recording side's receive (or send) time in ns since the Unix
epoch; `publish_time` is the same; `sequence` counts per channel. A metadata record `mbcx` holds
the robot id, the protocol version and what the recorder was told (timing, motor, body).

Recording never blocks the caller: `McapRecorder.tap` only enqueues; a writer thread writes.
"""

from __future__ import annotations

import json
import queue
import threading
import time
import typing
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, Iterator, Mapping

from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from protocol.helpers.cli_errors import UsageError
from protocol.codec import COLLISION_SCHEMA, CONSOLIDATION_SCHEMA, SCHEMAS
from protocol.declared_senses import DeclaredSenses
from protocol.keys import Keys
from protocol.messages import (
    PROTOCOL_VERSION,
    Ack,
    Command,
    EpisodeStart,
    Frame,
    Telemetry,
    TrialEnd,
    TrialStart,
)
from protocol import messages as _messages

MESSAGE_ENCODING = "msgpack"
SCHEMA_ENCODING = "jsonschema"
METADATA_NAME = "mbcx"
NESTED = {"Collision": COLLISION_SCHEMA, "Consolidation": CONSOLIDATION_SCHEMA,
          "DeclaredSenses": {f.name: (None, False) for f in fields(DeclaredSenses)}}  # every entry optional


# --- JSON schemas of the wire messages, derived from protocol.messages --------------------------


def _json_type(annotation: str) -> dict[str, Any]:
    hints = {"int": {"type": "integer"}, "float": {"type": "number"}, "bool": {"type": "boolean"},
             "str": {"type": "string"}, "bytes": {"type": "string", "contentEncoding": "msgpack bin"},
             "dict": {"type": "object"}, "tuple[float, float]": {"type": "array", "items": {"type": "number"},
                                                                 "minItems": 2, "maxItems": 2}}
    nullable = annotation.endswith(" | None")
    base = annotation.removesuffix(" | None")
    if base in hints:
        out = dict(hints[base])
    elif base in NESTED:
        out = _object_schema(getattr(_messages, base), nested=NESTED[base])
    else:  # a Literal alias of protocol.messages
        out = {"type": "string", "enum": list(typing.get_args(getattr(_messages, base)))}
    if nullable:
        out = {"anyOf": [out, {"type": "null"}]}
    return out


def _object_schema(cls: type, type_name: str | None = None, nested: dict | None = None) -> dict[str, Any]:
    wire = nested if nested is not None else SCHEMAS[cls]  # the codec's rules: which fields are required
    props: dict[str, Any] = {}
    required = []
    if type_name is not None:
        props["v"] = {"const": PROTOCOL_VERSION}
        props["type"] = {"const": type_name}
        required += ["v", "type"]
    for f in fields(cls):
        props[f.name] = _json_type(str(f.type))
        if wire[f.name][1]:
            required.append(f.name)
    return {"type": "object", "title": cls.__name__, "properties": props, "required": required,
            "additionalProperties": False}


def json_schema(*classes: type) -> dict[str, Any]:
    """jsonschema of one message type, or `oneOf` several (the control channel)."""
    names = {Frame: "frame", Command: "command", EpisodeStart: "episode_start", TrialStart: "trial_start",
             TrialEnd: "trial_end", Ack: "ack", Telemetry: "telemetry"}
    schemas = [_object_schema(c, names[c]) for c in classes]
    schema = schemas[0] if len(schemas) == 1 else {"oneOf": schemas}
    return {"$schema": "https://json-schema.org/draft/2020-12/schema",
            "description": "mbcx protocol v1 message, msgpack-encoded (docs/protocol.md)", **schema}


def channel_layout(keys: Keys) -> dict[str, tuple[str, dict[str, Any]]]:
    """topic -> (schema name, jsonschema) for one robot's recording."""
    return {
        keys.frame: ("mbcx.frame", json_schema(Frame)),
        keys.cmd: ("mbcx.command", json_schema(Command)),
        keys.control: ("mbcx.control", json_schema(EpisodeStart, TrialStart, TrialEnd, Ack)),
        keys.telemetry: ("mbcx.telemetry", json_schema(Telemetry)),
    }


# --- writing ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class ChannelSpec:
    """A channel beyond the protocol's: how its messages and its schema are encoded (MCAP spec)."""

    message_encoding: str  # e.g. "protobuf", "json"
    schema_name: str  # e.g. "foxglove.RawImage"
    schema_encoding: str  # e.g. "protobuf" (a FileDescriptorSet), "jsonschema"
    schema_data: bytes


class McapRecorder:
    """`with McapRecorder(path, robot_id) as rec: link.taps.append(rec.tap)`; closes the file at exit.

    `tap(key, payload, direction, perf_ns)` matches `protocol.robot_link.Tap`; times are taken with
    `time.perf_counter_ns()` by the caller and converted to wall-clock ns here.
    """

    def __init__(self, path: str | Path, robot_id: str = "robot0", metadata: dict[str, str] | None = None,
                 extra_channels: Mapping[str, ChannelSpec] | None = None) -> None:
        self.path = Path(path)
        self.extra_channels = dict(extra_channels or {})
        self.keys = Keys(robot_id)
        self.metadata = {"robot_id": robot_id, "protocol_version": str(PROTOCOL_VERSION), **(metadata or {})}
        self.counts: dict[str, int] = {}
        self._queue: queue.SimpleQueue = queue.SimpleQueue()
        self._offset_ns = time.time_ns() - time.perf_counter_ns()
        self._thread: threading.Thread | None = None
        self._subscribers: list[Any] = []

    def __enter__(self) -> "McapRecorder":
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self.path, "wb")
        self._writer = Writer(self._file, compression=CompressionType.ZSTD)
        self._writer.start(profile="", library="mbcx protocol.recording")
        self._channels: dict[str, int] = {}
        for topic, (name, schema) in channel_layout(self.keys).items():
            schema_id = self._writer.register_schema(name, SCHEMA_ENCODING, json.dumps(schema).encode())
            self._channels[topic] = self._writer.register_channel(topic, MESSAGE_ENCODING, schema_id)
            self.counts[topic] = 0
        for topic, spec in self.extra_channels.items():
            schema_id = self._writer.register_schema(spec.schema_name, spec.schema_encoding, spec.schema_data)
            self._channels[topic] = self._writer.register_channel(topic, spec.message_encoding, schema_id)
            self.counts[topic] = 0
        self._writer.add_metadata(METADATA_NAME, {k: str(v) for k, v in self.metadata.items()})
        self._thread = threading.Thread(target=self._drain, name="mcap-writer", daemon=True)
        self._thread.start()
        return self

    def tap(self, key: str, payload: bytes, direction: str, perf_ns: int) -> None:
        """Record one payload (thread-safe, never blocks)."""
        self._queue.put((key, payload, perf_ns + self._offset_ns))

    def put(self, topic: str, data: bytes, log_time_ns: int) -> None:
        """Record one message of an extra channel; `log_time_ns` since the Unix epoch (never blocks)."""
        self._queue.put((topic, data, log_time_ns))

    def subscribe(self, session: Any, key: str) -> None:
        """Also record what arrives on `key` (e.g. telemetry) through `session`'s subscriber."""
        def on_sample(sample: Any) -> None:
            self.tap(key, sample.payload.to_bytes(), "in", time.perf_counter_ns())

        self._subscribers.append(session.declare_subscriber(key, on_sample))

    def _drain(self) -> None:
        while True:
            item = self._queue.get()
            if item is None:
                return
            key, payload, log_ns = item
            channel = self._channels.get(key)
            if channel is None:
                continue
            self._writer.add_message(channel, log_time=log_ns, data=payload, publish_time=log_ns,
                                     sequence=self.counts[key])
            self.counts[key] += 1

    def __exit__(self, *exc: object) -> None:
        for sub in self._subscribers:
            try:
                sub.undeclare()
            except Exception:  # the session was closed first: the subscriber went with it
                pass
        self._subscribers.clear()
        self._queue.put(None)
        if self._thread is not None:
            self._thread.join()
        self._writer.finish()
        self._file.close()


# --- reading ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class Entry:
    topic: str
    log_time_ns: int
    payload: bytes
    sequence: int


@dataclass(frozen=True)
class Recording:
    metadata: dict[str, str]
    entries: list[Entry]  # in log-time order

    @property
    def robot_id(self) -> str:
        """The namespace the recording was made under (metadata key "robot_id", or the legacy "robot")."""
        return self.metadata.get("robot_id", self.metadata.get("robot", "robot0"))

    def on(self, topic: str) -> Iterator[Entry]:
        return (e for e in self.entries if e.topic == topic)


def read_recording(path: str | Path) -> Recording:
    """All entries of an MCAP recording, in log-time order, and its `mbcx` metadata; UsageError
    naming the file when it is not a readable MCAP file (OSError when it cannot be opened)."""
    with open(path, "rb") as f:
        try:
            reader = make_reader(f)
            metadata: dict[str, str] = {}
            for record in reader.iter_metadata():
                if record.name == METADATA_NAME:
                    metadata = dict(record.metadata)
            entries = [Entry(channel.topic, message.log_time, bytes(message.data), message.sequence)
                       for _, channel, message in reader.iter_messages(log_time_order=True)]
        except Exception as exc:  # the mcap reader's errors have no common base (struct.error, its own, EOF)
            raise UsageError(f"{path}: not a readable MCAP recording ({type(exc).__name__}: {exc});"
                             " give a file written by `simhost record` or `run --record`") from exc
    return Recording(metadata, entries)
