"""CX equations against hand-worked cases (docs/model.md §6)."""

import math

import numpy as np
import pytest

from controller import central_complex as cx
from controller.settings import LEFT, RIGHT

PI = math.pi
DEG = PI / 180.0


@pytest.mark.parametrize(
    "a, expected",
    [(0.5, 0.5), (PI, PI), (-PI, PI), (3 * PI / 2, -PI / 2), (-3 * PI / 2, PI / 2),
     (7 * PI, PI), (2 * PI, 0.0), (-0.1, -0.1)],
)
def test_wrap_angle_to_half_open_interval(a, expected):
    assert cx.wrap_angle(a) == pytest.approx(expected, abs=1e-12)
    assert -PI < cx.wrap_angle(a) <= PI


def test_goal_direction():
    assert cx.goal_direction(1.0, 1.0, 1.0, 3.0) == pytest.approx(PI / 2)
    assert cx.goal_direction(0.0, 0.0, -1.0, -1.0) == pytest.approx(-3 * PI / 4)


def test_mb_modulation_eq_mb_modulation():
    # φ = π (z_L − z_R): z = (0.25, 0.75) → −π/2; a depressed left side → turn right (φ < 0)
    assert cx.mb_modulation(0.25, 0.75) == pytest.approx(-PI / 2)
    assert cx.mb_modulation(1.0, 1.0) == 0.0
    assert cx.mb_modulation(1.0, 0.0) == pytest.approx(PI)


def test_steering_error_wraps_eq_angle2rotate():
    # θ = 170°, σ = −170°: θ − σ = 340° → −20°
    assert cx.steering_error(170 * DEG, -170 * DEG, 0.0) == pytest.approx(-20 * DEG)
    # plus φ = −90° → −110°
    assert cx.steering_error(170 * DEG, -170 * DEG, -PI / 2) == pytest.approx(-110 * DEG)
    # θ = −170°, σ = 170°, φ = +π: −340° + 180° = −160°
    assert cx.steering_error(-170 * DEG, 170 * DEG, PI) == pytest.approx(-160 * DEG)


def test_lowpass_published_filter():
    assert cx.lowpass(1.0, 0.0, 0.95) == pytest.approx(0.95)
    assert cx.lowpass(0.0, 1.0, 0.95) == pytest.approx(0.05)


def test_wall_straight_ahead_tie_goes_left():
    # heading 0, wall ahead: push γ_c = π. Both tangents ±π/2 are at exactly π/2 from σ;
    # the tie escapes to the left (CCW) and books the obstacle on the right.
    assert cx.escape_tangent(PI, 0.0) == pytest.approx(PI / 2)
    assert cx.collision_side(PI, 0.0) == RIGHT
    assert cx.discrete_escape_frames(PI, 0.0) == 18  # 2⌊(180 − 90)/10⌋


def test_wall_ahead_when_heading_north():
    sigma = PI / 2
    gamma_c = -PI / 2
    assert cx.collision_side(gamma_c, sigma) == RIGHT
    assert cx.wrap_angle(cx.escape_tangent(gamma_c, sigma)) == pytest.approx(PI)  # west = left


def test_hit_on_left_front_almost_side_on():
    # obstacle at bearing +90° − 0.1 rad (left, a little ahead); push γ_c = −π/2 − 0.1
    gamma_c = -PI / 2 - 0.1
    assert cx.collision_side(gamma_c, 0.0) == LEFT
    assert cx.escape_tangent(gamma_c, 0.0) == pytest.approx(-0.1)  # along the obstacle
    # |γ_c − σ| = 95.7° → 2⌊0.57⌋ = 0: no escape for the discrete robot
    assert cx.discrete_escape_frames(gamma_c, 0.0) == 0


@pytest.mark.parametrize(
    "gamma_c, side, gamma_e, frames",
    [
        (-3 * PI / 4, LEFT, -PI / 4, 8),  # obstacle left-front at +45°
        (3 * PI / 4, RIGHT, PI / 4, 8),  # obstacle right-front at −45°
        (PI / 4, RIGHT, -PI / 4, 0),  # obstacle behind-right, pushed forward-left
        (-PI / 4, LEFT, PI / 4, 0),  # obstacle behind-left
    ],
)
def test_escape_geometry_table(gamma_c, side, gamma_e, frames):
    sigma = 0.3  # rotate the whole case: the geometry is relative to the heading
    assert cx.collision_side(gamma_c + sigma, sigma) == side
    got = cx.escape_tangent(gamma_c + sigma, sigma)
    assert cx.wrap_angle(got - sigma) == pytest.approx(gamma_e)
    assert abs(cx.wrap_angle(got - sigma)) < PI / 2
    assert abs(cx.wrap_angle(got - (gamma_c + sigma))) == pytest.approx(PI / 2)
    assert cx.discrete_escape_frames(gamma_c + sigma, sigma) == frames


@pytest.mark.parametrize("rel_deg, frames", [(99.0, 0), (100.0, 2), (110.0, 4), (119.9, 4),
                                             (135.0, 8), (170.0, 16), (180.0, 18), (-150.0, 12)])
def test_discrete_escape_duration_formula(rel_deg, frames):
    sigma = 1.0
    assert cx.discrete_escape_frames(sigma + rel_deg * DEG, sigma) == frames


def test_discrete_duration_uses_the_turn_step():
    assert cx.discrete_escape_frames(PI, 0.0, turn_deg=30.0) == 6  # 2⌊90/30⌋


def test_escape_target_approach_the_papers_shape():
    # γ_c = π, γ_e = π/2, τ_c = 15: θ'_j = π − (π/2)·j/15
    for j in (0, 5, 14):
        expected = cx.wrap_angle(PI - (PI / 2) * j / 15)
        got = cx.escape_target(PI, PI / 2, j, 15, "approach")
        assert cx.wrap_angle(got - expected) == pytest.approx(0.0, abs=1e-12)
    assert cx.escape_target(PI, PI / 2, 5, 15, "approach") == pytest.approx(5 * PI / 6)
    # it approaches but does not reach γ_e
    assert cx.escape_target(PI, PI / 2, 14, 15, "approach") > PI / 2 + 0.05


def test_escape_target_crosses_the_wrap_point():
    # γ_c = 3π/4 + 0.5 (wraps), γ_e = γ_c − π/2: the target moves by −π/2 in total
    gamma_c = cx.wrap_angle(3 * PI / 4 + 0.5)
    gamma_e = cx.wrap_angle(gamma_c - PI / 2)
    mid = cx.escape_target(gamma_c, gamma_e, 5, 10, "approach")
    assert cx.wrap_angle(mid - (gamma_c - PI / 4)) == pytest.approx(0.0, abs=1e-12)


def test_escape_target_tangent_and_reach_the_authors_shapes():
    assert cx.escape_target(PI, PI / 2, 0, 18, "tangent") == PI / 2
    assert cx.escape_target(PI, PI / 2, 9, 18, "tangent") == PI / 2
    assert cx.escape_target(PI, PI / 2, 0, 15, "reach") == pytest.approx(PI)
    assert cx.escape_target(PI, PI / 2, 14, 15, "reach") == pytest.approx(PI / 2)
    assert cx.escape_target(PI, PI / 2, 7, 15, "reach") == pytest.approx(3 * PI / 4)
    assert cx.escape_target(PI, PI / 2, 0, 1, "reach") == PI / 2  # a one-frame escape: the tangent


def _rules(mode: str, countdown: str = "tau_c", glancing: bool = False, tangent: str = "perpendicular"):
    return cx.EscapeRules(mode=mode, tau_c_velocity=15, turn_deg=10.0, countdown=countdown,
                          glancing=glancing, tangent=tangent)


def test_plan_escape():
    plan = cx.plan_escape(7, PI, 0.0, _rules("velocity"))
    assert plan is not None and cx.collision_side(PI, 0.0) == RIGHT
    assert (plan.t_c, plan.frames, plan.side) == (7, 15, RIGHT)
    assert plan.gamma_e == pytest.approx(PI / 2)
    assert cx.collision_side(-PI / 2 - 0.1, 0.0) == LEFT
    assert cx.plan_escape(7, -PI / 2 - 0.1, 0.0, _rules("discrete")) is None  # τ_c = 0: no escape


def test_published_escape_lengths_rules_4_5_and_v5():
    # rule 5: K = 2⌊(|ρ| − 90°)/10°⌋ as written, K + 1 frames; rule 4: K ≤ 0 → one frame
    assert cx.escape_length(PI, 0.0, _rules("discrete", "tau_c_plus_one")) == 19  # K = 18, exact π
    head_on = math.atan2(0.0, -0.25) - 1e-15  # a hair below π, as atan2 paths give
    assert cx.discrete_escape_countdown(head_on, 0.0) == 16
    assert cx.escape_length(head_on, 0.0, _rules("discrete", "tau_c_plus_one")) == 17
    glancing = -100 * DEG + 1e-12  # |ρ| just under 100°: K = 0
    assert cx.discrete_escape_countdown(glancing, 0.0) == 0
    assert cx.escape_length(glancing, 0.0, _rules("discrete", "tau_c_plus_one")) == 0
    assert cx.escape_length(glancing, 0.0, _rules("discrete", "tau_c_plus_one", glancing=True)) == 1
    assert cx.escape_length(-95 * DEG, 0.0, _rules("discrete", "tau_c", glancing=True)) == 1
    # the paper's rule keeps a rounding guard: |ρ| = 100° less an ulp still gives τ_c = 2
    assert cx.escape_length(glancing, 0.0, _rules("discrete", "tau_c")) == 2
    # V5: 16 frames on the velocity robot
    assert cx.escape_length(PI, 0.0, _rules("velocity", "tau_c_plus_one")) == 16


def test_authors_tangent_bug_v5():
    # axis-aligned pushes: a true tangent (either perpendicular, the one ahead)
    assert cx.authors_tangent(PI, -0.5) == pytest.approx(-PI / 2)
    assert cx.authors_tangent(0.0, 0.3) == pytest.approx(PI / 2)
    # a diagonal push: atan2(F_x, F_y) = π/2 − γ_c is not perpendicular to it
    assert cx.authors_tangent(PI / 4, 0.0) == pytest.approx(PI / 4)
    plan = cx.plan_escape(0, PI / 4, 0.0, _rules("velocity", tangent="authors"))
    assert plan is not None and plan.gamma_e == pytest.approx(PI / 4)


def test_v2_v3_v6_sides_and_signs():
    assert cx.push_side(-0.1, 0.0) == LEFT and cx.push_side(0.1, 0.0) == RIGHT
    assert cx.push_side(0.7, 0.7) is None
    assert cx.goal_side(0.5, 0.0) == LEFT and cx.goal_side(-0.5, 0.0) == RIGHT
    assert cx.goal_side(1.0, 1.0) is None
    # V3 in the authors' code: the whole steering error, φ included
    assert cx.steering_side(0.2, 0.0, -0.5) == RIGHT and cx.steering_side(0.2, 0.0, 0.0) == LEFT
    assert cx.steering_side(-0.2, 0.0, 0.5) == LEFT and cx.steering_side(0.3, 0.5, 0.2) is None
    assert cx.steering_side(3.0, 0.0, 0.5) == RIGHT  # 3.5 rad wraps to the right
    assert cx.goal_behind_sign(0.0, 0.2) == 1.0 and cx.goal_behind_sign(PI, 0.0) == -1.0
    assert cx.goal_behind_sign(PI / 2, 0.0) == 0.0


def test_float32_bearing_rule_8():
    b = cx.float32_bearing(10 * DEG, 0.0)
    assert b == float(np.float32(10 * DEG)) and b != 10 * DEG


def test_motor_discrete_threshold_is_inclusive():
    turn = 10 * DEG
    assert cx.motor_discrete(10 * DEG, turn) == "left"
    assert cx.motor_discrete(9.99 * DEG, turn) == "forward"
    assert cx.motor_discrete(-10 * DEG, turn) == "right"
    assert cx.motor_discrete(-9.99 * DEG, turn) == "forward"
    assert cx.motor_discrete(PI, turn) == "left"


def test_motor_velocity():
    assert cx.motor_velocity(0.0) == (1.0, 0.0)
    v, w = cx.motor_velocity(PI / 2)
    assert (v, w) == (pytest.approx(0.0, abs=1e-12), pytest.approx(1.0))  # CCW positive
    v, w = cx.motor_velocity(PI)
    assert (v, w) == (pytest.approx(-1.0), pytest.approx(0.0, abs=1e-12))  # target behind
    v, w = cx.motor_velocity(-PI / 4)
    assert (v, w) == (pytest.approx(math.sqrt(0.5)), pytest.approx(-math.sqrt(0.5)))


def test_within_radius():
    assert cx.within_radius(0.0, 0.0, 0.2, 0.0, 0.2)
    assert not cx.within_radius(0.0, 0.0, 0.2, 0.01, 0.2)


def test_published_action_filter_breaks_left_right_loops() -> None:
    from controller.central_complex import filter_discrete_action

    def run(actions: list[str]) -> list[str]:
        last, count, out = None, 0, []
        for a in actions:
            a = filter_discrete_action(a, last, count)
            count = count + 1 if a == last else 1
            last = a
            out.append(a)
        return out

    # a reversal becomes forward; the next turn (after a forward) is allowed again
    assert run(["left", "right", "left", "right"]) == ["left", "forward", "left", "forward"]
    # nine identical turns, then the tenth becomes forward
    assert run(["left"] * 11) == ["left"] * 9 + ["forward", "left"]
    # forward and stop pass through
    assert run(["forward", "stop", "right", "forward"]) == ["forward", "stop", "right", "forward"]


def test_action_filter_is_a_setting_off_by_default() -> None:
    from controller.settings import AgentSettings

    assert AgentSettings(profile="paper").for_motor("discrete").discrete_action_filter == "none"
    assert AgentSettings().for_motor("discrete").discrete_action_filter == "break_turn_loops"  # rule 1
    assert AgentSettings().for_motor("velocity").discrete_action_filter == "none"
    assert AgentSettings.from_mapping({"discrete_action_filter": "break_turn_loops"}).discrete_action_filter == "break_turn_loops"
    # the value's old spelling still reads
    assert AgentSettings.from_mapping({"discrete_action_filter": "published"}).discrete_action_filter == "break_turn_loops"
    with pytest.raises(ValueError, match="discrete_action_filter"):
        AgentSettings.from_mapping({"discrete_action_filter": "always"})


@pytest.mark.parametrize("heading", [0.0, 0.3, -2.9, PI, 1e-7])
def test_a_bumper_zone_centre_is_the_head_on_tie(heading):
    # a centre zone's report: the zone's bearing 0 turned into the world with the heading, + π
    gamma_c = cx.wrap_angle(heading + 0.0 + PI)
    assert cx.is_head_on(gamma_c, heading)
    assert not cx.is_head_on(cx.wrap_angle(gamma_c + 1e-6), heading)  # a measured direction near it
    assert not cx.is_head_on(cx.wrap_angle(heading + PI - 30 * DEG), heading)  # Kobuki's side zone edge


def test_head_on_escape_side_turns_towards_the_goal():
    # goal 40° to the left: the obstacle is booked on the right, and the escape turns left
    side = cx.head_on_escape_side(40 * DEG, 0.0)
    assert side == RIGHT
    assert cx.tangent_away_from(PI, side) == pytest.approx(PI / 2)
    side = cx.head_on_escape_side(-40 * DEG, 0.0)
    assert side == LEFT
    assert cx.tangent_away_from(PI, side) == pytest.approx(-PI / 2)
    assert cx.head_on_escape_side(0.0, 0.0) is None  # goal dead ahead: no side to prefer


def test_plan_escape_with_a_side_keeps_the_push_and_its_length():
    rules = cx.EscapeRules(mode="discrete", tau_c_velocity=15, turn_deg=10.0, countdown="tau_c",
                           glancing=False, tangent="perpendicular")
    own = cx.plan_escape(3, PI, 0.0, rules)
    given = cx.plan_escape(3, PI, 0.0, rules, side=LEFT)
    assert (own.side, given.side) == (RIGHT, LEFT)
    assert own.gamma_e == pytest.approx(PI / 2) and given.gamma_e == pytest.approx(-PI / 2)
    assert (given.t_c, given.gamma_c, given.frames) == (own.t_c, own.gamma_c, own.frames)
    # without a side it is the escape of before, tangent for tangent
    for gamma_c in (PI - 0.2, -PI / 2 - 0.1, 2.0):
        plan = cx.plan_escape(0, gamma_c, 0.0, rules)
        if plan is not None:
            assert plan.gamma_e == cx.escape_tangent(gamma_c, 0.0)
            assert plan.side == cx.collision_side(gamma_c, 0.0)
