"""Bumper layouts: which zone a contact presses, by its bearing; what a pressed zone reports."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from protocol.angles import wrap_angle
from protocol.bumpers import (BUMPER_LAYOUTS, BumperLayout, BumperZone, bumper_layout, contact_bearing,
                              pressed_push, pressed_zones, push_direction, zones_bearing)

bearings = st.floats(min_value=-math.pi, max_value=math.pi, allow_nan=False)
headings = st.floats(min_value=-10.0, max_value=10.0, allow_nan=False)


def zone_name(layout: str, degrees: float) -> str | None:
    zone = bumper_layout(layout).zone_of(math.radians(degrees))
    return None if zone is None else zone.name


def test_kobuki_zones_are_its_gazebo_plugins_ranges() -> None:
    # left (30°, 90°], centre [−30°, 30°], right [−90°, −30°) (docs/senses.md, "Bumpers")
    assert [zone_name("kobuki", d) for d in (-90, -60, -30.001, -30, 0, 30, 30.001, 60, 90)] == \
        ["right", "right", "right", "centre", "centre", "centre", "left", "left", "left"]
    assert zone_name("kobuki", -90.001) is None and zone_name("kobuki", 90.001) is None


def test_create3_has_five_sectors_of_36_degrees_closed_at_their_right_end() -> None:
    layout = bumper_layout("create3")
    assert [z.high_deg - z.low_deg for z in layout.zones] == [36.0] * 5
    assert [z.centre_deg for z in layout.zones] == [-72.0, -36.0, 0.0, 36.0, 72.0]
    assert [zone_name("create3", d) for d in (-90, -54.001, -54, -18, 17.999, 18, 54, 89.999)] == \
        ["right", "right", "front_right", "front_center", "front_center", "front_left", "left", "left"]
    assert zone_name("create3", 90) is None


@given(bearings)
def test_a_contact_presses_at_most_one_zone_and_only_inside_the_front_arc(bearing: float) -> None:
    for layout in ("kobuki", "create3"):
        zones = [z for z in bumper_layout(layout).zones if z.contains(math.degrees(bearing))]
        assert len(zones) <= 1
        assert (bumper_layout(layout).zone_of(bearing) is None) == (not zones)
        if abs(bearing) > math.pi / 2:  # behind the bumper
            assert bumper_layout(layout).zone_of(bearing) is None


def test_a_rear_contact_presses_nothing() -> None:
    for layout in ("kobuki", "create3"):
        for degrees in (95, 135, 180, -180, -135, -95):
            assert zone_name(layout, degrees) is None


@given(bearings, headings)
def test_push_direction_and_contact_bearing_are_inverse(bearing: float, heading: float) -> None:
    back = contact_bearing(push_direction(bearing, heading), heading)
    assert abs(wrap_angle(back - bearing)) < 1e-9


def test_the_protocols_bump_switch_convention() -> None:
    # docs/protocol.md §3: front bumper heading + π, left heading − π/2, right heading + π/2
    h = 0.3
    assert push_direction(0.0, h) == pytest.approx(wrap_angle(h + math.pi))
    assert push_direction(math.pi / 2, h) == pytest.approx(wrap_angle(h - math.pi / 2))
    assert push_direction(-math.pi / 2, h) == pytest.approx(wrap_angle(h + math.pi / 2))


def test_zones_named_by_the_robots_messages() -> None:
    kobuki = bumper_layout("kobuki")
    assert [kobuki.zone_named(s).name for s in (0, 1, 2)] == ["left", "centre", "right"]  # BumperEvent LEFT, CENTER, RIGHT
    assert bumper_layout("create3").zone_named("bump_front_left").centre_deg == 36.0
    with pytest.raises(ValueError, match="no zone 3"):
        kobuki.zone_named(3)


def test_left_and_right_together_mean_straight_ahead() -> None:
    kobuki = bumper_layout("kobuki")
    assert zones_bearing([kobuki.zone_named(0), kobuki.zone_named(2)]) == pytest.approx(0.0, abs=1e-12)
    assert zones_bearing([kobuki.zone_named(0)]) == pytest.approx(math.radians(60.0))
    with pytest.raises(ValueError):
        zones_bearing([])


def test_bad_layouts_are_refused() -> None:
    with pytest.raises(ValueError, match="expected one of"):
        bumper_layout("roomba")
    with pytest.raises(ValueError, match="overlap"):
        BumperLayout("x", (BumperZone("a", 0, -10.0, 10.0), BumperZone("b", 1, 10.0, 20.0)))
    with pytest.raises(ValueError, match="low < high"):
        BumperZone("a", 0, 10.0, 10.0)
    with pytest.raises(ValueError, match="no zones"):
        BUMPER_LAYOUTS["continuous"].zone_of(0.0)


def test_pressed_zones_are_named_by_the_robots_own_signals() -> None:
    kobuki, create3 = bumper_layout("kobuki"), bumper_layout("create3")
    # kobuki_msgs/BumperEvent: LEFT 0, CENTER 1, RIGHT 2; returned in the layout's order, once each
    assert [z.name for z in pressed_zones(kobuki, [0, 2, 0])] == ["right", "left"]
    assert [z.name for z in pressed_zones(create3, ["bump_front_left", "bump_right"])] == ["right", "front_left"]
    assert pressed_zones(kobuki, []) == ()
    with pytest.raises(ValueError, match=r"no zone 3; expected one of \[2, 1, 0\]"):
        pressed_zones(kobuki, [3])
    with pytest.raises(ValueError, match="no zone 'bump_front'"):
        pressed_zones(create3, ["bump_front"])


@given(headings)
def test_a_pressed_zone_pushes_from_its_centre_turned_by_the_heading(heading: float) -> None:
    # docs/protocol.md §3: the push points away from the obstacle, world frame
    cases = {("kobuki", (1,)): 0.0, ("kobuki", (0,)): 60.0, ("kobuki", (2,)): -60.0, ("kobuki", (0, 2)): 0.0,
             ("create3", ("bump_left",)): 72.0, ("create3", ("bump_front_right",)): -36.0,
             ("create3", ("bump_front_left", "bump_front_center")): 18.0}
    for (layout, signals), bearing_deg in cases.items():
        push = pressed_push(pressed_zones(bumper_layout(layout), signals), heading)
        expected = wrap_angle(heading + math.radians(bearing_deg) + math.pi)
        assert abs(wrap_angle(push - expected)) < 1e-9, (layout, signals)
    with pytest.raises(ValueError, match="at least one"):
        pressed_push((), heading)
