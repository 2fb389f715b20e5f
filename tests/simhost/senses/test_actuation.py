"""The motors, tested by what the robot does for what it is told (simhost.senses.actuation, locobot_noise)."""

from __future__ import annotations

import math
import statistics

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from simhost.senses.actuation import ActuationSettings, CommandDelay, DiscreteActuation
from simhost.senses.locobot_noise import LOCOBOT_PROPORTIONAL, noisy_step, truncated_normal

FORWARD, TURN = 0.25, math.radians(10.0)  # the discrete robot's steps


def phi(z: float) -> float:
    return math.exp(-z * z / 2) / math.sqrt(2 * math.pi)


def cdf(z: float) -> float:
    return 0.5 * (1 + math.erf(z / math.sqrt(2)))


def truncated_mean(mean: float, variance: float, low: float, high: float = 3.0) -> float:
    """E of N(mean, variance) truncated to [mean + low σ, mean + high σ]: the model's reading of
    its second numbers as variances (docs/senses.md)."""
    sd = math.sqrt(variance)
    return mean + sd * (phi(low) - phi(high)) / (cdf(high) - cdf(low))


def steps(forward: float, turn: float, multiplier: float, n: int = 6000, seed: int = 0):
    rng = np.random.default_rng(seed)
    return [noisy_step(forward, turn, multiplier, rng) for _ in range(n)]


def test_multiplier_0_gives_exact_steps() -> None:
    for forward, turn in ((FORWARD, 0.0), (0.0, TURN), (0.0, -TURN)):
        for step in steps(forward, turn, 0.0, n=50):
            assert (step.forward, step.left, step.turn) == (forward, 0.0, turn)
    assert noisy_step(0.0, 0.0, 1.0, np.random.default_rng(0)) == noisy_step(0.0, 0.0, 0.0, np.random.default_rng(1))


def test_a_noisy_forward_step_drifts_as_the_locobot_model_says() -> None:
    m, model = 0.5, LOCOBOT_PROPORTIONAL.linear
    out = steps(FORWARD, 0.0, m)
    along_mean = truncated_mean(*model.along, low=max(-3.0, (-0.95 * FORWARD - model.along[0]) / math.sqrt(model.along[1])))
    assert statistics.fmean(s.forward for s in out) == pytest.approx(FORWARD + m * along_mean, abs=0.004)
    assert statistics.fmean(s.left for s in out) == pytest.approx(-m * model.right[0], abs=0.004)  # drifts right
    assert statistics.fmean(s.turn for s in out) == pytest.approx(m * model.rotation[0], abs=0.004)  # and turns left
    # the spread is the square root of the model's second number (a variance), truncated at ±3σ
    assert statistics.pstdev(s.left for s in out) == pytest.approx(m * math.sqrt(model.right[1]), rel=0.05)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_a_noisy_turn_overshoots_either_way(sign: float) -> None:
    m, model = 0.5, LOCOBOT_PROPORTIONAL.rotational
    out = steps(0.0, sign * TURN, m)
    low = (-0.95 * TURN - model.rotation[0]) / math.sqrt(model.rotation[1])
    expected = sign * (TURN + m * truncated_mean(*model.rotation, low=low))
    assert statistics.fmean(s.turn for s in out) == pytest.approx(expected, abs=0.003)
    assert statistics.fmean(s.forward for s in out) == pytest.approx(m * model.along[0], abs=0.002)


def test_the_robot_always_moves_the_way_it_was_told() -> None:
    for step in steps(FORWARD, 0.0, 1.0, n=3000):
        assert step.forward >= 0.05 * FORWARD - 1e-12
    for step in steps(0.0, -TURN, 1.0, n=3000):
        assert step.turn <= -0.05 * TURN + 1e-12


@given(st.floats(-2, 2), st.floats(0.01, 2), st.floats(-3, 0), st.floats(0, 3), st.integers(0, 2**32))
@settings(max_examples=100, deadline=None)
def test_truncated_normal_stays_within_its_bounds(mean, sd, low, high, seed) -> None:
    x = truncated_normal(np.random.default_rng(seed), mean, sd, low, high)
    assert mean + low * sd - 1e-12 <= x <= mean + high * sd + 1e-12


def test_discrete_actuation_draws_the_same_steps_in_the_same_trial() -> None:
    s = ActuationSettings(locobot_multiplier=0.5)
    a = DiscreteActuation(s)
    a.reset(2, "e3", 4)
    first = [a.step(FORWARD, 0.0) for _ in range(20)]
    a.reset(2, "e3", 1)
    [a.step(0.0, TURN) for _ in range(7)]
    a.reset(2, "e3", 4)
    assert [a.step(FORWARD, 0.0) for _ in range(20)] == first


@given(st.integers(0, 5), st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1)), min_size=1, max_size=30))
@settings(max_examples=60, deadline=None)
def test_a_command_is_applied_k_periods_late(k: int, commands) -> None:
    a = CommandDelay(ActuationSettings(command_latency=k))
    for _ in range(2):  # a second trial starts empty again
        a.reset()
        applied = [a.apply(v, w) for v, w in commands]
        for n, got in enumerate(applied):
            assert got == (commands[n - k] if n >= k else (0.0, 0.0))


def test_settings_of_the_other_robot_are_refused() -> None:
    ActuationSettings(locobot_multiplier=0.5, sliding=False).check_motor("discrete")
    ActuationSettings(command_latency=2).check_motor("velocity")
    with pytest.raises(ValueError, match="actuation.command_latency: applies to the other robot"):
        ActuationSettings(command_latency=1).check_motor("discrete")
    with pytest.raises(ValueError, match="actuation.sliding"):
        ActuationSettings(sliding=False).check_motor("velocity")


@pytest.mark.parametrize("change,match", [
    ({"locobot_multiplier": -0.1}, "locobot_multiplier"), ({"sliding": 1}, "sliding"),
    ({"command_latency": -1}, "command_latency"), ({"locobot_multiplier": float("inf")}, "locobot_multiplier"),
])
def test_bad_settings_are_refused_by_name(change: dict, match: str) -> None:
    with pytest.raises(ValueError, match=f"actuation.{match}"):
        ActuationSettings(**change)
