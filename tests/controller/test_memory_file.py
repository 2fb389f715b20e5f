"""Save / load of the memory: round trip, identical behaviour, atomic write, bad files."""

import os

import numpy as np
import pytest

from controller import memory_store
from controller.agent import Agent, Observation
from controller.settings import AgentSettings
from protocol.helpers.atomic_files import write_atomic
from tests.controller.images import structured_image

PI = np.pi
SETTINGS = AgentSettings(n_kc=8000, k=80, keep_best_checkpoint=True)


@pytest.fixture(scope="module")
def frames():
    rng = np.random.default_rng(9)
    return [structured_image(rng) for _ in range(60)]


def trial(agent: Agent, frames, hits: dict[int, float]):
    out = []
    for t, img in enumerate(frames):
        x = 0.05 * t
        out.append(agent.step(Observation(img, x, 0.1 * np.sin(t), 0.02 * t, t in hits,
                                          hits.get(t, 0.0))))
    return out


@pytest.fixture()
def trained(frames):
    agent = Agent(SETTINGS)
    agent.start_episode((10.0, 0.0), 0.2, "velocity")
    agent.start_trial(1)
    trial(agent, frames, {12: -2.0, 40: 2.2})
    agent.end_trial(True, 4.0)
    agent.start_trial(2)
    trial(agent, frames, {20: 3.0})
    agent.end_trial(True, 3.5)
    return agent


def test_round_trip_same_checksum_same_behaviour(trained, frames, tmp_path):
    path = tmp_path / "memory.mbcx"
    trained.save_memory(path)
    other = Agent(SETTINGS)
    other.start_episode((10.0, 0.0), 0.2, "velocity")
    assert other.memory_checksum() != trained.memory_checksum()
    other.load_memory(path)
    assert other.memory_checksum() == trained.memory_checksum()
    for agent in (trained, other):
        agent.start_trial(3)
    hits = {15: -2.5, 33: 1.9}
    assert trial(trained, frames, hits) == trial(other, frames, hits)
    assert trained.end_trial(True, 3.0) == other.end_trial(True, 3.0)
    assert other.memory_checksum() == trained.memory_checksum()


def test_reset_memory_false_keeps_a_loaded_memory(trained, tmp_path):
    path = tmp_path / "m.mbcx"
    trained.save_memory(path)
    robot = Agent(SETTINGS, motor="velocity")  # the arena the memory was made on (V8's mapping)
    robot.load_memory(path)
    robot.start_episode((3.0, 3.0), 0.2, "velocity", reset_memory=False)
    assert robot.memory_checksum() == trained.memory_checksum()


def test_atomic_write_keeps_the_old_file_when_replace_fails(trained, tmp_path, monkeypatch):
    path = tmp_path / "memory.mbcx"
    Agent(SETTINGS).save_memory(path)
    old = path.read_bytes()

    def broken_replace(src, dst):
        raise OSError("disk on fire")

    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(OSError, match="disk on fire"):
        trained.save_memory(path)
    assert path.read_bytes() == old
    assert sorted(p.name for p in tmp_path.iterdir()) == ["memory.mbcx"]  # no temp left


def test_corrupt_file_is_a_value_error(trained, tmp_path):
    path = tmp_path / "memory.mbcx"
    trained.save_memory(path)
    data = bytearray(path.read_bytes())
    # flip a byte inside the W array payload (the checksum catches it)
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    agent = Agent(SETTINGS)
    before = agent.memory_checksum()
    with pytest.raises(ValueError, match="memory.mbcx: (checksum|not a readable)"):
        agent.load_memory(path)
    assert agent.memory_checksum() == before  # nothing changed


@pytest.mark.parametrize("content, pattern", [
    (b"", "not a readable memory file"),
    (b"hello world", "not a readable memory file"),
])
def test_garbage_files(tmp_path, content, pattern):
    path = tmp_path / "bad.mbcx"
    path.write_bytes(content)
    with pytest.raises(ValueError, match=pattern):
        Agent(SETTINGS).load_memory(path)


def test_truncated_file(trained, tmp_path):
    path = tmp_path / "memory.mbcx"
    trained.save_memory(path)
    path.write_bytes(path.read_bytes()[:-100])
    with pytest.raises(ValueError, match="not a readable memory file"):
        Agent(SETTINGS).load_memory(path)


def test_missing_file(tmp_path):
    with pytest.raises(ValueError, match="cannot read memory file"):
        Agent(SETTINGS).load_memory(tmp_path / "nope.mbcx")


def test_mismatched_settings_are_named(trained, tmp_path):
    path = tmp_path / "memory.mbcx"
    trained.save_memory(path)
    other = Agent(AgentSettings(n_kc=8000, k=80, keep_best_checkpoint=True, seed=1))
    with pytest.raises(ValueError, match=r"settings.seed: expected 1, got 0"):
        other.load_memory(path)
    other = Agent(AgentSettings(n_kc=8000, k=80))
    with pytest.raises(ValueError, match=r"settings.keep_best_checkpoint: expected False"):
        other.load_memory(path)


def test_foreign_format_and_version(tmp_path):
    data = memory_store.pack({"w": np.ones(3, np.float32)}, {"settings": {}})
    arrays, meta = memory_store.unpack(data)
    assert np.array_equal(arrays["w"], np.ones(3)) and meta == {"settings": {}}
    path = tmp_path / "other.mbcx"
    write_atomic(path, data)
    with pytest.raises(ValueError, match="settings.n_pn: expected 1089, got None"):
        Agent(SETTINGS).load_memory(path)


def test_checksum_is_deterministic_and_sensitive():
    a = {"w": np.ones((2, 3), np.float32), "n": np.array([1], np.int64)}
    b = {"n": np.array([1], np.int64), "w": np.ones((2, 3), np.float32)}
    assert memory_store.arrays_checksum(a) == memory_store.arrays_checksum(b)
    b["w"][1, 2] = 0.0
    assert memory_store.arrays_checksum(a) != memory_store.arrays_checksum(b)
