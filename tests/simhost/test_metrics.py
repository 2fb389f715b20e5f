"""SPL, path length, collisions, both success rules, trial monitor and aggregation."""

import math

import pytest

from simhost.world.polyline import path_length
from simhost.task.metrics import (
    TrialMonitor,
    TrialResult,
    count_collisions,
    is_success,
    mean_collisions,
    mean_spl,
    spl,
    success_rate,
    summarize,
)


def test_path_length_of_a_hand_made_polyline():
    assert path_length([(0, 0), (3, 4), (3, 5.25)]) == pytest.approx(6.25)
    assert path_length([(0, 0, 0), (0, 0, 2)]) == 2.0
    assert path_length([(1, 1)]) == 0.0
    with pytest.raises(ValueError, match="points"):
        path_length([1, 2, 3])


def test_spl_hand_computed():
    assert spl(True, 5.0, 6.25) == pytest.approx(0.8)
    assert spl(False, 5.0, 6.25) == 0.0
    assert spl(True, 5.0, 4.0) == 1.0  # p < l clamps to 1
    assert spl(True, 5.0, 5.0) == 1.0
    with pytest.raises(ValueError, match="geodesic_length"):
        spl(True, 0.0, 1.0)
    with pytest.raises(ValueError, match="path_length"):
        spl(True, 1.0, float("nan"))


def test_success_rules():
    goal = (1.0, 1.0)
    assert is_success("centre_within", (1.1, 1.1), goal)  # 0.14 m
    assert not is_success("centre_within", (1.2, 1.2), goal)  # 0.28 m
    assert is_success("centre_within", (1.2, 1.0), goal)  # exactly 0.2 m counts
    assert not is_success("stop_within", (1.1, 1.1), goal)  # no stop, no success
    assert is_success("stop_within", (1.1, 1.1), goal, stopped=True)
    assert not is_success("stop_within", (1.3, 1.0), goal, stopped=True)
    with pytest.raises(ValueError, match="rule"):
        is_success("nearby", (0, 0), goal)


def test_collision_counting():
    hits = [False, True, True, False, True, False, False, True]
    assert count_collisions(hits) == 3  # events: rising edges
    assert count_collisions(hits, "frames") == 4
    assert count_collisions([True, True]) == 1
    assert count_collisions([]) == 0


def monitor(rule, **kw):
    return TrialMonitor("ep", 1, start_xy=(0.0, 0.0), goal_xy=(5.0, 0.0),
                        geodesic_length=5.0, rule=rule, **kw)


def test_centre_within_ends_on_the_first_frame_inside():
    m = monitor("centre_within")
    xs = [1.0, 2.0, 3.0, 4.0, 4.85, 5.0]
    outcomes = [m.step((x, 0.0), collided=(x == 2.0 or x == 3.0)) for x in xs[:5]]
    assert outcomes == [None, None, None, None, "success"]
    with pytest.raises(ValueError, match="already ended"):
        m.step((5.0, 0.0))
    r = m.result()
    assert (r.success, r.outcome, r.frames, r.collisions) == (True, "success", 5, 1)
    assert r.path_length == pytest.approx(4.85)
    assert r.spl == 1.0  # entered the success disk before travelling l


def test_stop_within_needs_a_stop_inside():
    m = monitor("stop_within")
    for x in (1.0, 2.0, 3.0, 4.0, 5.0):
        assert m.step((x, 0.0)) is None  # at the goal but no stop yet
    assert m.step((5.0, 1.25)) is None
    assert m.step((5.0, 1.25 - 1.1), stopped=True) == "success"  # 0.15 m away, stop
    r = m.result()
    assert r.path_length == pytest.approx(6.25 + 1.1)
    assert r.spl == pytest.approx(5.0 / 7.35)


def test_stop_outside_fails_and_says_why():
    m = monitor("stop_within")
    m.step((1.0, 0.0))
    assert m.step((2.0, 0.0), stopped=True) == "aborted"
    r = m.result()
    assert not r.success and r.spl == 0.0
    assert "stopped 3.000 m from the goal" in r.reason
    # The same stop under centre_within is ignored.
    c = monitor("centre_within")
    assert c.step((2.0, 0.0), stopped=True) is None


def test_timeout_and_abort():
    m = monitor("centre_within", max_frames=3)
    assert [m.step((0.1 * k, 0.0)) for k in (1, 2, 3)] == [None, None, "timeout"]
    assert m.result().outcome == "timeout" and m.result().frames == 3
    a = monitor("centre_within")
    a.step((1.0, 0.0))
    with pytest.raises(ValueError, match="not ended"):
        a.result()
    a.abort("controller vanished")
    assert a.result().outcome == "aborted" and a.result().reason == "controller vanished"


def test_frames_collision_counting():
    m = monitor("centre_within", collision_counting="frames")
    for x in (0.5, 1.0, 1.5):
        m.step((x, 0.0), collided=True)
    m.abort("stop")
    assert m.result().collisions == 3


def result(success, spl_value, collisions, path=5.0):
    return TrialResult("ep", 1, success, spl_value, path, 5.0, collisions, 10,
                       "success" if success else "timeout")


def test_aggregation():
    rs = [result(True, 0.8, 0), result(False, 0.0, 3), result(True, 1.0, 1),
          result(False, 0.0, 4)]
    assert success_rate(rs) == 0.5
    assert mean_spl(rs) == pytest.approx(0.45)
    assert mean_collisions(rs) == 2.0
    s = summarize(rs)
    assert (s.n, s.success_rate, s.collisions, s.path_length) == (4, 0.5, 2.0, 5.0)
    assert s.spl == pytest.approx(0.45)
    with pytest.raises(ValueError, match="at least one"):
        summarize([])


def test_trial_result_validates():
    with pytest.raises(ValueError, match="outcome"):
        TrialResult("ep", 1, True, 1.0, 5.0, 5.0, 0, 10, "won")
    with pytest.raises(ValueError, match="contradicts"):
        TrialResult("ep", 1, True, 1.0, 5.0, 5.0, 0, 10, "timeout")
    with pytest.raises(ValueError, match="spl"):
        TrialResult("ep", 1, False, 0.5, 5.0, 5.0, 0, 10, "timeout")
    with pytest.raises(ValueError, match="collisions"):
        TrialResult("ep", 1, False, 0.0, 5.0, 5.0, -1, 10, "timeout")
    assert math.isclose(result(True, 0.8, 0).spl, 0.8)
