"""The adapter template's bumpers (deploy/robot_adapter.py): the zones pressed, named by the robot's
own signals in a layout of protocol/bumpers.py, become one Collision whose direction is their
centre turned by the odometry's heading; and the template declares its senses from its settings."""

from __future__ import annotations

import math

import pytest

from deploy.robot_adapter import Bumpers, RobotSettings, zones_collision
from protocol.angles import wrap_angle
from protocol.declared_senses import DeclaredSenses
from protocol.messages import Collision


def push(heading: float, bearing_deg: float) -> float:
    """docs/protocol.md §3, written out: the push from an obstacle at `bearing_deg` (body frame,
    left positive) points away from it, in the world frame."""
    return wrap_angle(heading + math.radians(bearing_deg) + math.pi)


@pytest.mark.parametrize("heading", [0.0, 0.7, -2.9])
def test_kobuki_zones_become_their_centres_in_the_world_frame(heading: float) -> None:
    for pressed, bearing in (({1}, 0.0), ({0}, 60.0), ({2}, -60.0), ({0, 1}, 30.0), ({0, 2}, 0.0)):
        c = zones_collision("kobuki", pressed, heading)
        assert c.hit and c.force == 0.0
        assert abs(wrap_angle(c.direction - push(heading, bearing))) < 1e-9, pressed
    # a front bump is pushed backwards; a left one towards the back right
    assert zones_collision("kobuki", {1}, 0.0).direction == pytest.approx(math.pi)
    assert zones_collision("kobuki", {0}, 0.0).direction == pytest.approx(math.radians(-120))
    assert zones_collision("kobuki", set(), heading) == Collision(hit=False)


def test_create3_sectors_become_their_centres() -> None:
    for frame_id, bearing in (("bump_right", -72.0), ("bump_front_right", -36.0), ("bump_front_center", 0.0),
                              ("bump_front_left", 36.0), ("bump_left", 72.0)):
        c = zones_collision("create3", {frame_id}, 0.4)
        assert abs(wrap_angle(c.direction - push(0.4, bearing))) < 1e-9, frame_id


def test_an_unknown_zone_is_refused_naming_it() -> None:
    with pytest.raises(ValueError, match="bumper layout 'kobuki': no zone 7"):
        zones_collision("kobuki", {7}, 0.0)
    with pytest.raises(ValueError, match="no zone 'bump_front_center'"):
        zones_collision("kobuki", {"bump_front_center"}, 0.0)


def test_the_bumpers_read_then_report() -> None:
    class Pressed(Bumpers):
        def read(self) -> set[int | str]:
            return {"bump_front_left"}

    c = Pressed("create3").collision(1.0)
    assert c.hit and abs(wrap_angle(c.direction - push(1.0, 36.0))) < 1e-9
    assert Bumpers("kobuki").collision(1.0) == Collision(hit=False)  # the placeholder reads nothing
    with pytest.raises(ValueError, match="no zones"):
        Bumpers("continuous")


def test_the_template_declares_its_senses_from_its_settings() -> None:
    assert RobotSettings().senses() == DeclaredSenses(pose="odometry", bumpers="kobuki")
    s = RobotSettings(bumper_layout="create3", heading_source="gyro", camera_delay_frames=1)
    assert s.senses() == DeclaredSenses(pose="odometry", heading="gyro", bumpers="create3", camera_delay_frames=1)
    for bad, match in (({"bumper_layout": "continuous"}, "bumper_layout"), ({"bumper_layout": "roomba"}, "bumper_layout"),
                       ({"heading_source": "compass"}, "senses.heading"),
                       ({"camera_delay_frames": -2}, "senses.camera_delay_frames")):
        with pytest.raises(ValueError, match=match):
            RobotSettings(**bad)
