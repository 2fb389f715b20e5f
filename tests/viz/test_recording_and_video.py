"""A run recorded with the Foxglove channels and filmed: the file is read back with the `mcap`
reader, every channel decoded by the schema stored in it (protobuf through its FileDescriptorSet,
JSON through its JSON schema, msgpack through the protocol codec), and the values are checked
against the run's own records; the videos open with OpenCV and hold one frame per camera frame."""

from __future__ import annotations

import json
import math
from contextlib import ExitStack
from pathlib import Path

import cv2
import jsonschema
import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from protocol.codec import decode
from protocol.keys import Keys
from protocol.messages import Telemetry
from simhost.task.episode_runner import EpisodePlan, run_episode
from simhost.viz.run_options import attach
from simhost.viz.scene_markers import scene_from_rects
from simhost.world.kinematic import KinematicRobot, room_with_obstacle
from tests.processes import robot_link, controller_process, new_endpoint
from tests.bodies import small_kinematic, task_of

ROBOT = "robot0"
TRIALS, FRAMES = 2, 60


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> dict:
    """One kinematic lockstep episode (2 trials x <= 60 frames), recorded and filmed."""
    out = tmp_path_factory.mktemp("viz")
    rects = room_with_obstacle()
    scene = scene_from_rects(rects)
    body = KinematicRobot(rects, small_kinematic("discrete"))
    plan = EpisodePlan(episode_id="viz-0", start=(1.0, 3.0, 0.0), goal=(5.0, 3.0), motor="discrete",
                       task=task_of("discrete", FRAMES), max_trials=TRIALS, stop_when_learnt=False, agent={"variant": "full"})
    endpoint = new_endpoint()
    with controller_process(endpoint, log_path=out / "controller.log"), robot_link(endpoint) as link, \
            ExitStack() as stack:
        attached = attach(stack, link, robot_id=ROBOT, scene=scene, record=out / "run.mcap",
                          metadata={"recorder": "test"}, video_dir=out / "video")
        link.wait_for_controller()
        records = run_episode(link, body, plan)
    return {"path": out / "run.mcap", "records": records, "scene": scene, "plan": plan, "video": attached.video}


def decoded_channels(path: Path) -> dict[str, list]:
    """topic -> [(log_time, decoded message)], each decoded by the schema stored with its channel."""
    out: dict[str, list] = {}
    factory = DecoderFactory()
    with open(path, "rb") as f:
        reader = make_reader(f)
        for channel in reader.get_summary().channels.values():
            out[channel.topic] = []
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            if channel.message_encoding == "protobuf":
                assert schema.encoding == "protobuf" and schema.name.startswith("foxglove.")
                value = factory.decoder_for(channel.message_encoding, schema)(message.data)
                assert type(value).__name__ == schema.name.removeprefix("foxglove.")
            elif channel.message_encoding == "json":
                assert schema.encoding == "jsonschema"
                value = json.loads(message.data)
                jsonschema.validate(value, json.loads(schema.data))
            else:  # the protocol's own channels: msgpack, validated by the codec
                assert channel.message_encoding == "msgpack" and schema.encoding == "jsonschema"
                value = decode(message.data)
            out[channel.topic].append((message.log_time, value))
    return out


def by_trial(entries: list, bounds: list[tuple[int, int]]) -> list[list]:
    return [[m for t, m in entries if lo <= t < hi] for lo, hi in bounds]


def test_every_channel_decodes_by_its_schema_and_matches_the_run(run: dict) -> None:
    channels = decoded_channels(run["path"])
    keys = Keys(ROBOT)
    raw = {keys.frame, keys.cmd, keys.control, keys.telemetry}
    foxglove = {f"/{ROBOT}/camera", "/tf", f"/{ROBOT}/path", f"/{ROBOT}/goal", "/scene", f"/{ROBOT}/mb",
                f"/{ROBOT}/events", f"/{ROBOT}/true_path"}
    assert set(channels) == raw | foxglove
    records = run["records"]
    assert len(records) == TRIALS

    # Trial boundaries from the raw control channel (the times of the trial_start requests).
    starts = [t for t, m in channels[keys.control] if type(m).__name__ == "TrialStart"]
    bounds = list(zip(starts, starts[1:] + [2**63]))
    cameras = by_trial(channels[f"/{ROBOT}/camera"], bounds)
    transforms = by_trial(channels["/tf"], bounds)
    for record, images, tfs in zip(records, cameras, transforms):
        published = len(record.commands)  # lockstep: one command per frame published
        assert len(images) == len(tfs) == published > 10
        assert all(i.width == 64 and i.height == 64 and i.encoding == "rgb8" and i.step == 192
                   and len(i.data) == 64 * 64 * 3 for i in images)
        for tf, (x, y), heading in zip(tfs, record.path, record.headings):
            assert (tf.parent_frame_id, tf.child_frame_id) == ("world", "base_link")
            assert tf.translation.x == pytest.approx(x) and tf.translation.y == pytest.approx(y)
            yaw = 2 * math.atan2(tf.rotation.z, tf.rotation.w)
            assert math.remainder(yaw - heading, math.tau) == pytest.approx(0.0, abs=1e-9)

    # The last path message of each trial is the trial's poses.
    paths = by_trial(channels[f"/{ROBOT}/path"], bounds)
    for record, trial_paths in zip(records, paths):
        poses = trial_paths[-1].poses
        assert len(poses) == len(record.commands)
        assert np.allclose([(p.position.x, p.position.y) for p in poses], record.path[:len(poses)])

    # MB signals: the protocol telemetry's values, trial and frame.
    telemetry = [m for _, m in channels[keys.telemetry]]
    mb = [m for _, m in channels[f"/{ROBOT}/mb"]]
    assert len(mb) == len(telemetry) > 0 and all(isinstance(t, Telemetry) for t in telemetry)
    for m, t in zip(mb, telemetry):
        assert (m["frame"], m["trial"], m["z_left"], m["z_right"], m["phi"], m["mode"]) == \
               (t.seq, t.trial, t.z_left, t.z_right, t.phi, t.mode)
        assert (m["dan_left"], m["dan_right"]) == (int(t.dan_left), int(t.dan_right))
    assert {m["trial"] for m in mb} == {1, 2}
    assert min(min(m["z_left"], m["z_right"]) for m in mb if m["trial"] == 2) < 1.0, "trial 2 sees learnt views"
    assert sum(m["dan_left"] + m["dan_right"] for m in mb) > 0, "the collisions made DANs fire"

    # Goal, scene, events.
    goal = channels[f"/{ROBOT}/goal"][-1][1]
    assert (goal.pose.position.x, goal.pose.position.y) == run["plan"].goal
    first_scene = channels["/scene"][0][1]
    entities = {e.id: e for e in first_scene.entities}
    assert len(entities["scene"].cubes) == len(run["scene"].walls) and entities["goal"].cylinders
    events = by_trial(channels[f"/{ROBOT}/events"], bounds)
    for record, logs in zip(records, events):
        texts = [e.message for e in logs]
        assert sum(t.startswith("collision") for t in texts) == record.collisions
        assert any(t.startswith(f"trial {record.spec.trial} ends: {record.outcome}") for t in texts)
        assert any("consolidation" in t for t in texts)


def test_video_per_trial_has_the_trials_frames(run: dict) -> None:
    video = run["video"]
    assert sorted(video.files) == [1, 2]
    for record in run["records"]:
        path = video.files[record.spec.trial]
        capture = cv2.VideoCapture(str(path))
        assert capture.isOpened(), path
        count, shape = 0, None
        while True:
            ok, image = capture.read()
            if not ok:
                break
            count, shape = count + 1, image.shape
        capture.release()
        assert count == len(record.commands) == video.frames_written[record.spec.trial]
        assert shape == (256 + 84, 512, 3)
