"""The MB-CX agent: one frame in, one command out (docs/model.md, all sections).

Pure model code: no I/O except ``save_memory`` / ``load_memory``, no Zenoh, no clocks.
The node (``controller/node.py``) feeds it decoded frames and sends its commands.
"""

from __future__ import annotations

import dataclasses
import math
import os
import types

import numpy as np

from controller import central_complex as cx
from controller.memory_consolidation import ConsolidationReport
from controller.mushroom_body import ARENA_FIELDS, MushroomBody
from controller.settings import LEFT, RIGHT, AgentSettings
from controller.vision import Vision
from protocol.motors import DISCRETE_MODE, VELOCITY_MODE, motor_kind

_MIN_PATH = 1e-9  # [m] floor of the path length in the SPL proxy success / p


@dataclasses.dataclass(frozen=True)
class Observation:
    """One frame of sensor data (docs/model.md §2)."""

    image: np.ndarray  # (H, W, 3) uint8 RGB or (H, W) uint8 mono, front camera
    x: float  # [m] odometry position, world frame
    y: float  # [m]
    heading: float  # [rad] σ_t, world frame, counter-clockwise positive
    collision_hit: bool = False  # a collision event this frame
    collision_direction: float = 0.0  # [rad] γ_c, world frame, pointing away from the obstacle


@dataclasses.dataclass(frozen=True)
class StepOutput:
    """The command for one frame, plus what the model computed (telemetry)."""

    linear: float  # [1] v ∈ [−1, 1] (velocity motor; discrete: 1 forward, else 0)
    angular: float  # [1] ω ∈ [−1, 1], CCW positive (discrete: +1 left, −1 right, else 0)
    action: str | None  # "forward" | "left" | "right" | "stop"; velocity motor: None or "stop"
    z_left: float  # [1] left MBON output ∈ [0, 1] (1.0 when the MB is off)
    z_right: float  # [1] right MBON output ∈ [0, 1]
    phi: float  # [rad] MB modulation φ used in Δσ (0 when the MB is off)
    mode: str  # "goal" | "escape" | "stop"
    learned: tuple[int, int]  # (d_L, d_R): DANs whose depression was applied this frame


def escape_rules(rules: AgentSettings, motor: str) -> cx.EscapeRules:
    """The escape rules of settings filled in for `motor` (`AgentSettings.for_motor`)."""
    return cx.EscapeRules(
        mode=motor_kind(motor).mode, tau_c_velocity=rules.tau_c_velocity, turn_deg=rules.discrete_turn_deg,
        countdown=rules.rule("escape_countdown"), glancing=rules.rule("glancing_escape"),
        tangent=rules.rule("tangent_formula"))


def _arena_key(rules: AgentSettings) -> tuple:
    """What an MB arena is built from: two rule sets with the same key can share one arena."""
    return (tuple(getattr(rules, f) for f in ARENA_FIELDS), rules.history_length(), rules.consolidation,
            rules.history_padding)


class Agent:
    """Insect-inspired point-goal navigator (Lu & Webb's MB-CX model).

    Call ``start_episode`` (resets all memory), then per trial ``start_trial``, ``step``
    for every frame, and ``end_trial`` (memory consolidation).

    ======================  ===========================  =================================
    input (``Observation``)  range / unit                 meaning
    ======================  ===========================  =================================
    image                   uint8 (H, W, 3) or (H, W)    front camera frame, any size
    x, y                    [m], world frame             odometry position
    heading                 [rad], CCW positive          σ_t
    collision_hit           bool                         collision event this frame
    collision_direction     [rad], world frame           γ_c, pointing away from obstacle
    ======================  ===========================  =================================

    ======================  ===========================  =================================
    output (``StepOutput``)  range / unit                 meaning
    ======================  ===========================  =================================
    linear, angular         [−1, 1]                      (cos Δσ, sin Δσ); 0, 0 at "stop"
    action                  forward|left|right|stop      discrete motor (velocity: stop)
    z_left, z_right         [0, 1]                       MBON outputs (visual novelty)
    phi                     [−π, π] rad                  MB modulation φ
    mode                    goal|escape|stop             what θ was this frame
    learned                 (0|1, 0|1)                   DAN (left, right) that learned
    ======================  ===========================  =================================

    Per frame: θ = θ* (or the escape target θ'), Δσ = wrap(θ − σ + φ), motor mapping. The
    robot stops (mode "stop") once its odometry is within ``success_radius`` of the goal;
    nothing else happens in that frame (no collision handling, no learning, no vision).
    Variants (``settings.variant``): ``A1`` skips collisions, vision and MB; ``A2`` escapes
    but skips vision and MB (φ = 0, no learning); ``full`` runs everything.
    The rules of ``settings.profile`` (``controller/profiles.py``) are filled in for the motor
    at ``start_episode``; the MB arena is built for them (once, unless a later episode's motor
    needs another arena size; an arena built for the other motor is then kept, and taken up again,
    its memory reset, when that motor comes back).
    """

    def __init__(self, settings: AgentSettings | None = None, motor: str = "discrete") -> None:
        """``motor``: the motor kind the arena is first built for (``start_episode`` may rebuild
        it once if an episode's motor needs another size, e.g. rule V7)."""
        self._settings = settings if settings is not None else AgentSettings()
        s = self._settings
        self._uses_mb = s.uses_mb
        self._uses_escape = s.uses_escape
        self._turn = math.radians(s.discrete_turn_deg)
        self._rules = s.for_motor(motor)
        # for_motor once per motor kind, not per episode: each call leaves a tuple of len(RULES) in
        # CPython's free lists, which only a full collection empties (docs/long-runs.md "The heap")
        self._filled: dict[str, AgentSettings] = {motor: self._rules}
        self._mb = MushroomBody(self._rules, motor)
        self._other_arenas: dict[tuple, MushroomBody] = {}  # built for another motor's rules (start_episode)
        self._vision = Vision(self._rules, motor)
        self._configure(motor)
        self._last_action: str | None = None  # for the published action filter
        self._action_run = 0
        # episode
        self._motor: str | None = None
        self._mode: str | None = None  # the motor kind's command mode (protocol.motors)
        self._goal = (0.0, 0.0)
        self._radius = 0.0
        self._spl_kind: str | None = None  # "spl" or "proxy", fixed within an episode
        # trial
        self._trial = 0
        self._t = -1
        self._phi = 0.0
        self._escape: cx.EscapePlan | None = None
        self._last_head_on_side: int | None = None  # rule M1 "alternate": the side of the trial's last head-on hit

    @property
    def settings(self) -> AgentSettings:
        """The settings the agent was built with (read-only: its arenas and filled-in rules are theirs)."""
        return self._settings

    def _configure(self, motor: str) -> None:
        """Read the filled-in rules for ``motor`` into plain attributes (the per-frame path)."""
        r = self._rules
        self._tau_d = r.rule("tau_d")
        self._beta = float(r.rule("phi_lowpass"))
        self._escape_shape = r.rule("escape_shape")
        self._escape_rules = escape_rules(r, motor)
        self._filter_actions = (motor_kind(motor).mode == DISCRETE_MODE
                                and r.rule("discrete_action_filter") == "break_turn_loops")
        self._depress_first = r.rule("depress_before_read")
        self._end_learning_on_last_frame = r.rule("escape_end_learning") == "last_escape_frame"
        self._float32_compass = r.rule("compass_float32")
        self._mode_edges = r.rule("learning_events") == "mode_edges"
        self._end_side_rule = r.rule("escape_end_side")
        self._head_on_rule = r.rule("head_on_side")
        self._phi_in_escape = r.rule("phi_during_escape")
        self._phi_flip = r.rule("phi_goal_behind_flip")

    # -- episode / trial ----------------------------------------------------------------
    def start_episode(
        self,
        goal_xy: tuple[float, float],
        success_radius: float,
        motor: str,
        *,
        reset_memory: bool = True,
    ) -> None:
        """New episode: goal [m], success radius [m], motor kind; memory back to W_0.

        ``reset_memory=False`` keeps a loaded memory (a robot resuming its LTM); it is refused
        (ValueError) when the motor needs another arena than the one holding that memory.
        """
        mode = motor_kind(motor).mode  # ValueError for a kind this process does not know
        try:
            gx, gy = (float(v) for v in goal_xy)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"goal_xy: expected two numbers, got {goal_xy!r}") from exc
        if not (math.isfinite(gx) and math.isfinite(gy)):
            raise ValueError(f"goal_xy: expected finite numbers, got {goal_xy!r}")
        radius = float(success_radius)
        if not (math.isfinite(radius) and radius > 0.0):
            raise ValueError(f"success_radius: expected finite > 0 m, got {success_radius!r}")
        rules = self._filled.get(motor)
        if rules is None:
            rules = self._filled[motor] = self._settings.for_motor(motor)
        if rules != self._rules:
            arena, current = _arena_key(rules), _arena_key(self._rules)
            if arena != current:
                if not reset_memory:
                    raise ValueError(f"motor: a {motor} episode needs another MB arena than the "
                                     "one holding the memory to keep")
                # The other motor's arena is kept for when that motor comes back (its memory is
                # reset below, as a new one's would be): drawing an arena's connectivity is the
                # costly part of building one, and the benchmark alternates the two robots' episodes.
                self._other_arenas[current] = self._mb
                kept = self._other_arenas.pop(arena, None)
                self._mb = kept if kept is not None else MushroomBody(rules, motor)
            if rules.pn_mapping != self._rules.pn_mapping:
                self._vision = Vision(rules, motor)
            self._rules = rules
        self._configure(motor)
        self._motor, self._mode = motor, mode
        self._goal = (gx, gy)
        self._radius = radius
        self._spl_kind = None
        if reset_memory:
            self._mb.reset_memory()
        self.start_trial(0)

    def start_trial(self, trial: int) -> None:
        """New trial: the robot is back at the start; the view history, φ and escape reset."""
        if self._motor is None:
            raise RuntimeError("start_trial before start_episode")
        self._trial = int(trial)
        self._t = -1
        self._phi = 0.0
        self._escape = None
        self._last_head_on_side = None
        self._last_action, self._action_run = None, 0
        self._mb.reset_history()

    def end_trial(
        self, success: bool, path_length: float, spl: float | None = None
    ) -> ConsolidationReport:
        """Consolidate the trial's memory (docs/model.md §5 "Memory across trials"); report it.

        The comparison SPL_k ≥ SPL_{k−1} uses ``spl`` when given. Without it, it uses
        success / max(path_length, tiny): within an episode the geodesic length l is the
        same for every trial, so this orders trials as SPL = S·l/max(p, l) does (except
        when p < l, which only stopping inside the success radius allows; SPL caps both
        at 1, the proxy still prefers the shorter path). Mixing the two within an episode
        would compare different scales and is refused.
        """
        if self._motor is None:
            raise RuntimeError("end_trial before start_episode")
        p = float(path_length)
        if not (math.isfinite(p) and p >= 0.0):
            raise ValueError(f"path_length: expected finite ≥ 0 m, got {path_length!r}")
        if spl is None:
            kind, score = "proxy", (1.0 if success else 0.0) / max(p, _MIN_PATH)
        else:
            score = float(spl)
            if not (math.isfinite(score) and 0.0 <= score <= 1.0):
                raise ValueError(f"spl: expected a number in [0, 1], got {spl!r}")
            kind = "spl"
        if self._spl_kind not in (None, kind):
            raise ValueError(
                f"spl: expected {'a value' if self._spl_kind == 'spl' else 'None'} as in the "
                f"earlier trials of this episode, got {spl!r}")
        self._spl_kind = kind
        report = self._mb.end_trial(self._trial, score)
        self._t = -1
        self._escape = None
        return report

    # -- the frame ---------------------------------------------------------------------
    def step(self, obs: Observation) -> StepOutput:
        """One frame → one command (see the class docstring).

        Within a frame: (1) the goal check; (2) the collision and escape events of this frame
        decide which DANs fire; (3) with ``depress_before_read`` (rule 6) their depression is
        applied first; (4) the view is coded and z read, φ computed (rules 2, V6); (5)
        otherwise the depression is applied now, an escape's end taking its side from this
        frame's steering error when V3 says so; (6) the target and the motor command.
        """
        if self._motor is None:
            raise RuntimeError("step before start_episode")
        self._t += 1
        t = self._t
        sigma = obs.heading
        gx, gy = self._goal
        if cx.within_radius(obs.x, obs.y, gx, gy, self._radius):
            self._escape = None
            return StepOutput(0.0, 0.0, "stop", 1.0, 1.0, self._phi if self._uses_mb else 0.0,
                              "stop", (0, 0))
        theta_goal = cx.goal_direction(obs.x, obs.y, gx, gy)

        dan, ended = self._escape_events(t, obs, theta_goal) if self._uses_escape else ([0, 0], None)
        learned = (0, 0)
        if self._depress_first:  # the previous frame's view (not yet pushed) and φ
            learned = self._learn_events(dan, ended, theta_goal, sigma, self._phi, self._tau_d - 1)

        z_l = z_r = 1.0
        phi = 0.0
        if self._uses_mb:
            z_l, z_r = self._mb.observe(self._vision(obs.image))
            phi_new = cx.mb_modulation(z_l, z_r)
            if self._phi_flip:
                phi_new *= cx.goal_behind_sign(theta_goal, sigma)
            phi = cx.lowpass(self._phi, phi_new, self._beta) if self._beta > 0.0 else phi_new
            self._phi = phi
        if not self._depress_first:  # V3: this frame's steering error, this frame's φ
            learned = self._learn_events(dan, ended, theta_goal, sigma, phi, self._tau_d)

        esc = self._escape
        if esc is not None:
            theta = cx.escape_target(esc.gamma_c, esc.gamma_e, t - esc.t_c, esc.frames, self._escape_shape)
            mode = "escape"
            steer_phi = phi if self._phi_in_escape else 0.0
        else:
            theta, mode, steer_phi = theta_goal, "goal", phi
        if self._float32_compass and mode == "goal":  # rule 8: Habitat's float32 goal sensor
            dsigma = cx.wrap_angle(cx.float32_bearing(theta, sigma) + steer_phi)
        else:
            dsigma = cx.steering_error(theta, sigma, steer_phi)

        if self._mode == VELOCITY_MODE:
            linear, angular = cx.motor_velocity(dsigma)
            action = None
        else:
            action = cx.motor_discrete(dsigma, self._turn)
            if self._filter_actions:
                action = cx.filter_discrete_action(action, self._last_action, self._action_run)
                self._action_run = self._action_run + 1 if action == self._last_action else 1
                self._last_action = action
            linear, angular = _DISCRETE_COMMAND[action]
        return StepOutput(linear, angular, action, z_l, z_r, phi, mode, learned)

    def _escape_events(self, t: int, obs: Observation,
                       theta_goal: float) -> tuple[list[int], cx.EscapePlan | None]:
        """Start, restart or end the escape for frame t; return the DANs (d_L, d_R) that fire,
        and the escape that ends on this frame (its end's DAN is chosen by ``_fire_end_side``,
        once φ is known), else None.

        Paper: every collision fires its side's DAN and (re)starts the escape; the escape's end
        (first goal frame) fires the contralateral DAN. Rule 7: that end fires on the escape's
        last frame instead (a countdown of 1), if the escape has a countdown at all. Rule V2:
        only mode edges learn — a collision that starts an escape (side by the sign of the
        push, none when exactly ahead/behind), and the escape's end (side by V3's steering
        error or contralateral); a collision during an escape restarts it and learns nothing.
        Rule M1 (``_head_on_side``) may book a head-on push on another side than its own.
        """
        dan = [0, 0]
        esc = self._escape
        if obs.collision_hit:
            head_on_side = self._head_on_side(obs, theta_goal)
            plan = cx.plan_escape(t, obs.collision_direction, obs.heading, self._escape_rules, head_on_side)
            if self._mode_edges:
                if esc is None:
                    side = (head_on_side if head_on_side is not None
                            else cx.push_side(obs.collision_direction, obs.heading))
                    if side is not None:
                        dan[side] = 1
            else:
                dan[head_on_side if head_on_side is not None
                    else cx.collision_side(obs.collision_direction, obs.heading)] = 1  # ipsilateral
            self._escape = plan
            return dan, None
        if esc is None:
            return dan, None
        j = t - esc.t_c
        ends_here = (j == esc.frames - 1 and j >= 1) if self._end_learning_on_last_frame \
            else j >= esc.frames
        if j >= esc.frames:
            self._escape = None
        return dan, (esc if ends_here else None)

    def _head_on_side(self, obs: Observation, theta_goal: float) -> int | None:
        """Rule M1: the side a head-on push (a bumper's centre zone) books the obstacle on, None for
        the push's own side. "goal_side": the escape turns to the goal's side. "alternate": a trial's
        first head-on hit takes the push's side, a head-on hit during an escape keeps that escape's
        side, and one after an escape has ended takes the other side of the last head-on hit."""
        if self._head_on_rule == "push" or not cx.is_head_on(obs.collision_direction, obs.heading):
            return None
        if self._head_on_rule == "goal_side":
            return cx.head_on_escape_side(theta_goal, obs.heading)
        if self._escape is not None:
            side = self._escape.side
        elif self._last_head_on_side is None:
            side = cx.collision_side(obs.collision_direction, obs.heading)
        else:
            side = 1 - self._last_head_on_side
        self._last_head_on_side = side
        return side

    def _fire_end_side(self, dan: list[int], esc: cx.EscapePlan, theta_goal: float, sigma: float,
                       phi: float) -> None:
        """Fire the DAN of an escape's end: contralateral to the collision (paper), or by rule
        V3 the side of the steering error towards the goal, wrap(θ* + φ − σ) ("steering_error",
        the authors' code) or wrap(θ* − σ) ("goal_side", the bearing alone)."""
        if self._end_side_rule == "steering_error":
            side = cx.steering_side(theta_goal, sigma, phi)
        elif self._end_side_rule == "goal_side":
            side = cx.goal_side(theta_goal, sigma)
        else:
            side = 1 - esc.side
        if side is not None:
            dan[side] = 1

    def _learn_events(self, dan: list[int], ended: cx.EscapePlan | None, theta_goal: float, sigma: float,
                      phi: float, back: int) -> tuple[int, int]:
        """Fire an ending escape's DAN (``_fire_end_side``, with φ as given), then depress each
        MBON whose DAN fired for the view ``back`` frames behind the newest."""
        if ended is not None:
            self._fire_end_side(dan, ended, theta_goal, sigma, phi)
        if self._uses_mb and (dan[LEFT] or dan[RIGHT]):
            return self._learn(dan, back)
        return (0, 0)

    def _learn(self, dan: list[int], back: int) -> tuple[int, int]:
        """Depress each MBON whose DAN fired for the view ``back`` frames behind the newest."""
        return (int(bool(dan[LEFT]) and self._mb.learn(LEFT, back)),
                int(bool(dan[RIGHT]) and self._mb.learn(RIGHT, back)))

    # -- memory ------------------------------------------------------------------------
    def save_memory(self, path: str | os.PathLike[str]) -> None:
        """Write W, the STM/ITM/LTM ledger, SPL_{k−1} and the CP checkpoint atomically."""
        self._mb.save(path)

    def load_memory(self, path: str | os.PathLike[str]) -> None:
        """Load a memory saved by an agent with the same arena settings (else ValueError).

        Behaviour from the next trial on is identical to the saving agent's.
        """
        self._mb.load(path)
        self._t = -1
        self._phi = 0.0
        self._escape = None

    def memory_checksum(self) -> str:
        """SHA-256 hex of the memory (W, ledger, SPL_{k−1}, checkpoint)."""
        return self._mb.memory_checksum()

    def restore_best_checkpoint(self) -> int | None:
        """CP: continue from the best trial's start weights; returns that trial (or None)."""
        return self._mb.restore_best_checkpoint()

    def arena_nbytes(self) -> int:
        """Bytes of the MB arena (connectivity, W, ledger, history, checkpoint)."""
        return self._mb.arena_nbytes()

    @property
    def mushroom_body(self) -> MushroomBody:
        """The MB (for tests and the benchmark)."""
        return self._mb

    @property
    def vision(self) -> Vision:
        """The visual preprocessing (for tests and the benchmark)."""
        return self._vision


# (linear, angular) reported with each discrete action, for telemetry; read-only.
_DISCRETE_COMMAND = types.MappingProxyType({
    "forward": (1.0, 0.0),
    "left": (0.0, 1.0),
    "right": (0.0, -1.0),
})
