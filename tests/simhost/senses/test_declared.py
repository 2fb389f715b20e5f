"""A simulated body declares its senses from its settings, in the words a robot's adapter uses."""

from __future__ import annotations

from protocol.codec import decode, encode
from protocol.declared_senses import DeclaredSenses
from protocol.messages import EpisodeStart
from simhost.senses.declared import declared_senses
from simhost.senses.settings import SenseSettings, named_senses


def test_ideal_declares_the_truth_and_the_exact_push() -> None:
    assert declared_senses(SenseSettings()) == DeclaredSenses(pose="truth", bumpers="continuous", camera_delay_frames=0)


def test_typical_declares_odometry_with_its_heading_source_and_the_robots_bumper() -> None:
    velocity = declared_senses(named_senses("typical", "velocity"))
    assert velocity == DeclaredSenses(pose="odometry", heading="gyro", bumpers="create3", camera_delay_frames=2)
    discrete = declared_senses(named_senses("typical", "discrete"))
    assert (discrete.pose, discrete.heading, discrete.bumpers) == ("odometry", "gyro", "kobuki")
    message = EpisodeStart("e", (1.0, 0.0), 0.2, 10, "velocity", senses=velocity)
    assert decode(encode(message), EpisodeStart).senses == velocity
