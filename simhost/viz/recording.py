"""Foxglove channels in a protocol recording: the same MCAP file holds the raw protocol channels
(`protocol/recording.py`, what `simhost replay` reads) and the channels of `viz/channels.py`,
protobuf-encoded with Foxglove's own schemas (and JSON with a JSON schema for `/<robot_id>/mb`), so
Foxglove and Lichtblick decode every channel they show.

A simulated run adds what no robot can send: `/<robot_id>/true_path` (`foxglove.PosesInFrame`,
frame `world`), each trial's true poses, written at its end (`TruePaths`), beside `/<robot_id>/path`,
the poses the robot reported (its odometry, docs/senses.md).

    with McapRecorder(path, robot_id, extra_channels=channel_specs(robot_id)) as recorder, \\
         TapWorker(RunStream(robot_id, [FoxgloveView(McapSink(recorder), robot_id, scene)])) as worker:
        link.taps += [recorder.tap, worker.tap]
"""

from __future__ import annotations

import json
import time
from typing import Any

from foxglove.messages import PosesInFrame

from protocol.liveview.channels import pose, topics
from protocol.liveview.markers import WORLD, timestamp
from protocol.recording import ChannelSpec, McapRecorder


def true_path_topic(robot_id: str) -> str:
    return f"/{robot_id}/true_path"


def channel_specs(robot_id: str) -> dict[str, ChannelSpec]:
    """The MCAP channel of each Foxglove topic: protobuf with the SDK's schema, or JSON."""
    specs = {}
    for topic, kind in topics(robot_id).items():
        if isinstance(kind, dict):
            specs[topic] = ChannelSpec("json", kind["title"], "jsonschema", json.dumps(kind).encode())
        else:
            schema = kind.get_schema()
            specs[topic] = ChannelSpec("protobuf", schema.name, schema.encoding, bytes(schema.data))
    schema = PosesInFrame.get_schema()
    specs[true_path_topic(robot_id)] = ChannelSpec("protobuf", schema.name, schema.encoding, bytes(schema.data))
    return specs


class TruePaths:
    """`on_trial` of a recorded simulated run: writes the trial's true poses (`TrialRecord.path`,
    `headings`) to `/<robot_id>/true_path`, stamped at the trial's last pose (wall clock)."""

    def __init__(self, recorder: McapRecorder, robot_id: str) -> None:
        self.recorder, self.topic = recorder, true_path_topic(robot_id)

    def __call__(self, record: Any) -> None:
        ns = time.time_ns() - int((time.monotonic() - (record.stamps[-1] if record.stamps else time.monotonic())) * 1e9)
        message = PosesInFrame(timestamp=timestamp(ns), frame_id=WORLD,
                               poses=[pose(x, y, h) for (x, y), h in zip(record.path, record.headings)])
        self.recorder.put(self.topic, message.encode(), ns)


class McapSink:
    """A `ChannelSink` writing into a recorder opened with `channel_specs`."""

    def __init__(self, recorder: McapRecorder) -> None:
        self.recorder = recorder

    def log(self, topic: str, message: Any, ns: int) -> None:
        data = json.dumps(message, separators=(",", ":")).encode() if isinstance(message, dict) else message.encode()
        self.recorder.put(topic, data, ns)
