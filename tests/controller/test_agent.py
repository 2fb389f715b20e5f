"""The agent end to end: DAN sides and timing, variants, motors, stop, SPL bookkeeping.

These tests hold the paper's text (``profile="paper"``); the published profile's rules have
their own tests in ``test_published_profile.py``.
"""

import math

import numpy as np
import pytest

from controller.agent import Agent, Observation
from controller.settings import AgentSettings
from tests.controller.images import structured_image

PI = math.pi
LEFT_HIT = -2 * PI / 3  # heading 0, obstacle at +60° (left): push towards −120°
RIGHT_HIT = 2 * PI / 3  # obstacle at −60° (right)


@pytest.fixture(scope="module")
def frames():
    rng = np.random.default_rng(42)
    return [structured_image(rng) for _ in range(80)]


def run(agent: Agent, frames, n: int, hits: dict[int, float], pose=(0.0, 0.0, 0.0)):
    out = []
    for t in range(n):
        hit = t in hits
        out.append(agent.step(Observation(frames[t], *pose, hit, hits.get(t, 0.0))))
    return out


def z_of(agent: Agent, image) -> tuple[float, float]:
    """MBON outputs for one view, without learning (a fresh trial's first frame)."""
    agent.start_trial(99)
    o = agent.step(Observation(image, 0.0, 0.0, 0.0))
    return o.z_left, o.z_right


def make(motor: str, **kw) -> Agent:
    agent = Agent(AgentSettings(**{"profile": "paper", **kw}), motor=motor)
    agent.start_episode((100.0, 0.0), 0.2, motor)
    agent.start_trial(1)
    return agent


def test_left_collision_velocity_dan_sides_and_tau_d(frames):
    agent = make("velocity")  # τ_d = 6, τ_c = 15
    out = run(agent, frames, 50, {20: LEFT_HIT})
    assert out[20].learned == (1, 0) and out[20].mode == "escape"
    assert [o.mode for o in out[20:35]] == ["escape"] * 15
    assert out[35].mode == "goal" and out[35].learned == (0, 1)  # escape end: contralateral
    assert all(o.learned == (0, 0) for i, o in enumerate(out) if i not in (20, 35))
    z_l, z_r = z_of(agent, frames[14])  # the view τ_d = 6 frames before the collision
    assert z_l == 0.0 and z_r > 0.7
    z_l, z_r = z_of(agent, frames[29])  # the view 6 frames before the escape ended
    assert z_r == 0.0 and z_l > 0.7
    for t in (13, 15, 20):
        assert z_of(agent, frames[t])[0] > 0.5  # neighbours were not learned


def test_head_on_collision_discrete_dan_sides_and_tau_d(frames):
    agent = make("discrete")  # τ_d = 1
    out = run(agent, frames, 40, {10: PI})  # wall straight ahead: booked on the right
    assert out[10].learned == (0, 1)
    assert [o.mode for o in out[10:28]] == ["escape"] * 18  # τ_c = 2⌊(180−90)/10⌋
    assert out[28].learned == (1, 0) and out[28].mode == "goal"
    assert z_of(agent, frames[9])[1] == 0.0
    assert z_of(agent, frames[27])[0] == 0.0


def test_discrete_side_hit_without_escape_still_punishes(frames):
    agent = make("discrete")
    out = run(agent, frames, 15, {5: -PI / 2 - 0.1})  # obstacle left, almost side-on
    assert out[5].learned == (1, 0) and out[5].mode == "goal"
    assert all(o.mode == "goal" and o.learned == (0, 0) for o in out[6:])


def test_new_collision_restarts_the_escape(frames):
    agent = make("velocity")
    out = run(agent, frames, 50, {20: LEFT_HIT, 25: RIGHT_HIT})
    assert out[20].learned == (1, 0) and out[25].learned == (0, 1)
    assert out[35].learned == (0, 0) and out[35].mode == "escape"  # the first never ends
    assert out[40].learned == (1, 0) and out[40].mode == "goal"  # contralateral of right


def test_escape_target_drives_the_command(frames):
    agent = make("velocity")
    out = run(agent, frames, 2, {0: PI})  # frame 0 has no view to learn
    assert out[0].learned == (0, 0)
    # θ' = γ_c = π at the collision frame, φ = 0: Δσ = π → back away (v = −1)
    assert out[0].linear == pytest.approx(-1.0) and out[0].angular == pytest.approx(0.0, abs=1e-9)


def test_a1_never_escapes_and_never_looks(frames):
    agent = make("velocity", variant="A1")
    before = agent.memory_checksum()
    out = run(agent, frames, 40, {10: LEFT_HIT, 11: LEFT_HIT})
    assert all(o.mode == "goal" and o.learned == (0, 0) for o in out)
    assert all(o.phi == 0.0 and (o.z_left, o.z_right) == (1.0, 1.0) for o in out)
    assert agent.memory_checksum() == before
    assert agent.mushroom_body._frame == -1  # the MB never ran


def test_a2_escapes_but_phi_is_zero(frames):
    agent = make("velocity", variant="A2")
    before = agent.memory_checksum()
    out = run(agent, frames, 40, {10: LEFT_HIT})
    assert [o.mode for o in out[10:25]] == ["escape"] * 15 and out[25].mode == "goal"
    assert all(o.phi == 0.0 and o.learned == (0, 0) for o in out)
    assert agent.memory_checksum() == before
    assert agent.mushroom_body._frame == -1


def test_full_variant_steers_away_from_a_learned_view(frames):
    agent = make("velocity")
    run(agent, frames, 30, {20: LEFT_HIT})
    agent.start_trial(2)
    # goal 0.5 rad to the left; without the MB the robot would turn left
    o = agent.step(Observation(frames[14], 0.0, 0.0, -0.5))
    assert o.phi == pytest.approx(PI * (0.0 - o.z_right))  # φ = π(z_L − z_R) < 0
    assert o.angular < 0.0  # turns right, away from the left obstacle


def test_phi_lowpass(frames):
    agent = make("velocity", phi_lowpass=0.95)
    run(agent, frames, 30, {20: LEFT_HIT})
    agent.start_trial(2)  # φ state back to 0
    o = agent.step(Observation(frames[14], 0.0, 0.0, 0.0))
    assert o.phi == pytest.approx(0.05 * PI * (o.z_left - o.z_right))
    o2 = agent.step(Observation(frames[14], 0.0, 0.0, 0.0))
    assert o2.phi == pytest.approx(0.95 * o.phi + 0.05 * PI * (o2.z_left - o2.z_right))


def test_discrete_motor_mapping(frames):
    agent = make("discrete", variant="A1")
    img = frames[0]
    assert agent.step(Observation(img, 0.0, 0.0, 0.0)).action == "forward"
    assert agent.step(Observation(img, 0.0, 0.0, -PI / 2)).action == "left"
    o = agent.step(Observation(img, 0.0, 0.0, PI / 2))
    assert (o.action, o.linear, o.angular) == ("right", 0.0, -1.0)
    assert agent.step(Observation(img, 0.0, 0.0, math.radians(9.0))).action == "forward"


def test_velocity_motor_mapping(frames):
    agent = make("velocity", variant="A1")
    o = agent.step(Observation(frames[0], 0.0, 0.0, -PI / 2))  # goal 90° to the left
    assert o.action is None and o.linear == pytest.approx(0.0, abs=1e-12)
    assert o.angular == pytest.approx(1.0)


@pytest.mark.parametrize("motor", ["velocity", "discrete"])
def test_stop_within_success_radius(frames, motor):
    agent = make(motor)
    before = agent.memory_checksum()
    o = agent.step(Observation(frames[0], 99.85, 0.0, 1.0, True, PI))
    assert (o.mode, o.action, o.linear, o.angular) == ("stop", "stop", 0.0, 0.0)
    assert o.learned == (0, 0) and agent.memory_checksum() == before
    assert agent.step(Observation(frames[1], 99.7, 0.0, 1.0)).mode != "stop"


def test_end_trial_spl_and_proxy(frames):
    agent = make("velocity")
    r = agent.end_trial(True, 10.0)
    assert r.spl == pytest.approx(0.1) and r.spl_previous == 0.0
    r = agent.end_trial(True, 12.0)  # same episode: longer path → lower proxy
    assert r.spl == pytest.approx(1 / 12) and not r.consolidated
    with pytest.raises(ValueError, match="spl: expected None as in the earlier trials"):
        agent.end_trial(True, 10.0, spl=0.5)
    agent.start_episode((1.0, 0.0), 0.2, "velocity")
    r = agent.end_trial(False, 5.0, spl=0.0)
    assert r.spl == 0.0 and r.consolidated  # 0 ≥ SPL_0 = 0
    with pytest.raises(ValueError, match="spl: expected a number in \\[0, 1\\], got 1.5"):
        agent.end_trial(True, 5.0, spl=1.5)
    with pytest.raises(ValueError, match="path_length: expected finite ≥ 0 m, got nan"):
        agent.end_trial(True, float("nan"))


def test_selective_consolidation_through_the_agent(frames):
    agent = make("velocity")
    run(agent, frames, 30, {20: LEFT_HIT})
    r1 = agent.end_trial(False, 8.0, spl=0.0)
    assert (r1.views_learned_left, r1.views_learned_right) == (1, 0)  # escape did not end
    assert not r1.learning_finished  # the new memory is pending in ITM
    agent.start_trial(2)
    run(agent, frames, 5, {})
    r2 = agent.end_trial(True, 5.0, spl=0.8)
    assert r2.consolidated and r2.ltm_changed and (r2.ltm_views_left, r2.ltm_views_right) == (1, 0)
    agent.start_trial(3)
    run(agent, frames, 5, {})
    r3 = agent.end_trial(True, 5.0, spl=0.8)
    assert r3.learning_finished


def test_start_episode_resets_all_memory(frames):
    agent = make("velocity")
    fresh = agent.memory_checksum()
    run(agent, frames, 40, {20: LEFT_HIT})
    agent.end_trial(False, 3.0)
    assert agent.memory_checksum() != fresh
    agent.start_episode((1.0, 1.0), 0.2, "discrete")
    assert agent.memory_checksum() == fresh


def test_start_trial_abandons_an_escape(frames):
    agent = make("velocity")
    run(agent, frames, 25, {20: LEFT_HIT})
    agent.start_trial(2)
    assert agent.step(Observation(frames[0], 0.0, 0.0, 0.0)).mode == "goal"


def test_usage_errors():
    agent = Agent(AgentSettings(variant="A1", n_kc=1000, k=10))
    with pytest.raises(RuntimeError, match="step before start_episode"):
        agent.step(Observation(np.zeros((8, 8), np.uint8), 0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="motor: expected one of"):
        agent.start_episode((0.0, 0.0), 0.2, "legs")
    with pytest.raises(ValueError, match="success_radius: expected finite > 0 m"):
        agent.start_episode((0.0, 0.0), 0.0, "velocity")
    with pytest.raises(ValueError, match="goal_xy: expected finite numbers"):
        agent.start_episode((float("inf"), 0.0), 0.2, "velocity")
    with pytest.raises(ValueError, match="goal_xy: expected two numbers"):
        agent.start_episode((1.0,), 0.2, "velocity")


def test_best_checkpoint_restore(frames):
    agent = make("velocity", consolidation="unconditional", keep_best_checkpoint=True)
    fresh = agent.memory_checksum()
    agent.end_trial(True, 1.0, spl=0.9)  # trial 1, best, started from W_0
    agent.start_trial(2)
    run(agent, frames, 40, {20: LEFT_HIT})
    r = agent.end_trial(True, 1.0, spl=0.5)
    assert r.best_trial == 1
    assert agent.restore_best_checkpoint() == 1
    assert np.all(agent.mushroom_body.w == 1.0)
    assert agent.memory_checksum() != fresh  # the checkpoint itself is part of the memory


@pytest.mark.parametrize("end_side, learned_at_end", [
    ("steering_error", (0, 1)),  # V3 as the authors' code: wrap(θ* + φ − σ) = −π/2 → right
    ("goal_side", (0, 0)),  # the bearing alone: θ* = σ, no side
    ("contralateral", (1, 0)),  # the paper: opposite the collision's (right) side
])
def test_v3_an_escape_end_takes_its_side_from_this_frames_steering_error(frames, end_side, learned_at_end):
    # published velocity rules; the left MBON half depressed everywhere, so φ ≈ π (0.5 − 1) on
    # every novel view: the steering error at the escape's end is φ alone (goal straight ahead)
    agent = Agent(AgentSettings(escape_end_side=end_side), motor="velocity")
    agent.start_episode((100.0, 0.0), 0.2, "velocity")
    agent.start_trial(1)
    agent.mushroom_body.w[0, :] = 0.5
    out = run(agent, frames, 45, {20: RIGHT_HIT})
    events = [(t, o.learned) for t, o in enumerate(out) if o.learned != (0, 0)]
    end = next(t for t in range(21, 45) if out[t].mode == "goal")
    assert events[0] == (20, (0, 1))  # V2: the push's side on entering the escape
    assert out[end].phi == pytest.approx(PI * (0.5 - out[end].z_right), abs=1e-6) and out[end].phi < -1.0
    assert out[end].learned == learned_at_end
    assert events[1:] == ([(end, learned_at_end)] if learned_at_end != (0, 0) else [])


def test_an_arena_kept_for_the_other_motor_behaves_as_a_new_one(frames):
    """The published profile's velocity arena is smaller (rule V7): an agent alternating the two
    robots' episodes keeps both arenas, and an arena taken up again (its memory reset) gives the
    outputs a new agent's gives."""
    def episode(agent: Agent, motor: str) -> list:
        agent.start_episode((100.0, 0.0), 0.2, motor)
        agent.start_trial(1)
        out = run(agent, frames, 60, {10: LEFT_HIT, 30: RIGHT_HIT})
        agent.end_trial(False, 3.0)
        return out

    settings = AgentSettings(profile="published")
    agent = Agent(settings, motor="discrete")
    first_discrete = episode(agent, "discrete")
    discrete_arena = agent._mb
    velocity = episode(agent, "velocity")
    assert agent._mb is not discrete_arena and agent._mb.n_kc < discrete_arena.n_kc
    again = episode(agent, "discrete")
    assert agent._mb is discrete_arena  # kept, not drawn again
    assert again == first_discrete == episode(Agent(settings, motor="discrete"), "discrete")
    assert velocity == episode(Agent(settings, motor="velocity"), "velocity")
    assert any(o.learned != (0, 0) for o in again)  # the episodes learned: memory was there to reset


@pytest.mark.parametrize("goal_y, escape_turn, booked", [(30.0, "left", (0, 1)), (-30.0, "right", (1, 0))])
def test_head_on_side_goal_side_escapes_towards_the_goal(frames, goal_y, escape_turn, booked):
    # a bumper's centre zone: the push straight back along the heading (the exact tie); the escape
    # steers to its tangent (rule 3), so its first frame turns the way it escapes
    for rule, want_turn, want_dan in (("push", "left", (0, 1)), ("goal_side", escape_turn, booked)):
        agent = Agent(AgentSettings(profile="paper", head_on_side=rule, escape_shape="tangent"), motor="discrete")
        agent.start_episode((100.0, goal_y), 0.2, "discrete")
        agent.start_trial(1)
        out = run(agent, frames, 12, {10: PI})
        assert out[10].learned == want_dan and out[10].mode == "escape"
        assert out[11].action == want_turn, rule


def test_head_on_side_leaves_every_other_collision_alone(frames):
    outs = []
    for rule in ("push", "goal_side"):
        agent = Agent(AgentSettings(profile="paper", head_on_side=rule), motor="discrete")
        agent.start_episode((100.0, -30.0), 0.2, "discrete")
        agent.start_trial(1)
        outs.append(run(agent, frames, 40, {10: PI - 0.01, 25: LEFT_HIT}))
    assert outs[0] == outs[1]


def test_head_on_side_alternate_turns_the_other_way_at_the_next_head_on_hit(frames):
    agent = Agent(AgentSettings(profile="paper", head_on_side="alternate", escape_shape="tangent"), motor="discrete")
    agent.start_episode((100.0, 0.0), 0.2, "discrete")
    for trial in (1, 2):  # each trial starts with the push's own side again
        agent.start_trial(trial)
        out = run(agent, frames, 60, {5: PI, 10: PI, 40: PI})
        assert (out[5].learned, out[6].action) == ((0, 1), "left")  # as "push" books it
        assert (out[10].learned, out[11].action) == ((0, 1), "left")  # during that escape: its side
        assert out[39].mode == "goal"  # the escape from frame 10 (18 frames) has ended
        assert (out[40].learned, out[41].action) == ((1, 0), "right")  # the next one: the other side


def test_head_on_side_under_mode_edges_books_the_side_it_chooses(frames):
    # the velocity robot learns at mode edges (V2): the collision that starts an escape fires the
    # MBON of the side M1 books it on
    for rule, goal_y, dan in (("push", -30.0, (0, 1)), ("goal_side", -30.0, (1, 0)), ("goal_side", 30.0, (0, 1))):
        agent = Agent(AgentSettings(profile="published", head_on_side=rule), motor="velocity")
        agent.start_episode((100.0, goal_y), 0.2, "velocity")
        agent.start_trial(1)
        out = run(agent, frames, 12, {10: PI})
        assert out[10].learned == dan and out[10].mode == "escape", rule


def test_the_agents_settings_are_read_only(frames):
    agent = make("discrete")
    with pytest.raises(AttributeError):
        agent.settings = AgentSettings(profile="published")  # type: ignore[misc]


def test_head_on_side_other_than_push_refuses_the_authors_tangent():
    with pytest.raises(ValueError, match="head_on_side: 'alternate'.*tangent_formula 'authors'"):
        AgentSettings(head_on_side="alternate", tangent_formula="authors")
    AgentSettings(head_on_side="push", tangent_formula="authors")  # the push's own tangent: fine
