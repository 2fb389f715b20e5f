"""The MB-CX agent: one frame in, one command out (MODEL.md, all sections).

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
from controller.mushroom_body import MushroomBody
from controller.settings import LEFT, MOTOR_KINDS, RIGHT, AgentSettings
from controller.vision import Vision

_MIN_PATH = 1e-9  # [m] floor of the path length in the SPL proxy success / p


@dataclasses.dataclass(frozen=True)
class Observation:
    """One frame of sensor data (MODEL.md "Inputs per frame t")."""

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
    no collision handling or learning happens in that frame.
    Variants (``settings.variant``): ``A1`` skips collisions, vision and MB; ``A2`` escapes
    but skips vision and MB (φ = 0, no learning); ``full`` runs everything.
    """

    def __init__(self, settings: AgentSettings | None = None) -> None:
        self.settings = settings if settings is not None else AgentSettings()
        s = self.settings
        self._mb = MushroomBody(s)
        self._vision = Vision(s)
        self._uses_mb = s.uses_mb
        self._uses_escape = s.uses_escape
        self._beta = s.phi_lowpass
        self._profile = s.escape_profile
        self._turn = math.radians(s.discrete_turn_deg)
        self._filter_actions = s.discrete_action_filter == "published"
        self._last_action: str | None = None  # for the published action filter
        self._action_run = 0
        # episode
        self._motor: str | None = None
        self._goal = (0.0, 0.0)
        self._radius = 0.0
        self._tau_d = 0
        self._spl_kind: str | None = None  # "spl" or "proxy", fixed within an episode
        # trial
        self._trial = 0
        self._t = -1
        self._phi = 0.0
        self._escape: cx.EscapePlan | None = None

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

        ``reset_memory=False`` keeps a loaded memory (a robot resuming its LTM).
        """
        if motor not in MOTOR_KINDS:
            raise ValueError(f"motor: expected one of {list(MOTOR_KINDS)}, got {motor!r}")
        try:
            gx, gy = (float(v) for v in goal_xy)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"goal_xy: expected two numbers, got {goal_xy!r}") from exc
        if not (math.isfinite(gx) and math.isfinite(gy)):
            raise ValueError(f"goal_xy: expected finite numbers, got {goal_xy!r}")
        radius = float(success_radius)
        if not (math.isfinite(radius) and radius > 0.0):
            raise ValueError(f"success_radius: expected finite > 0 m, got {success_radius!r}")
        self._motor = motor
        self._goal = (gx, gy)
        self._radius = radius
        self._tau_d = self.settings.tau_d_for(motor)
        self._spl_kind = None
        if reset_memory:
            self._mb.reset_memory()
        self.start_trial(0)

    def start_trial(self, trial: int) -> None:
        """New trial: the robot is back at the start; the view history and escape reset."""
        if self._motor is None:
            raise RuntimeError("start_trial before start_episode")
        self._trial = int(trial)
        self._t = -1
        self._phi = 0.0
        self._escape = None
        self._last_action, self._action_run = None, 0
        self._mb.reset_history()

    def end_trial(
        self, success: bool, path_length: float, spl: float | None = None
    ) -> ConsolidationReport:
        """Consolidate the trial's memory (MODEL.md "Memory consolidation"); report it.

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
        """One frame → one command (see the class docstring)."""
        if self._motor is None:
            raise RuntimeError("step before start_episode")
        self._t += 1
        t = self._t
        sigma = obs.heading
        z_l = z_r = 1.0
        phi = 0.0
        if self._uses_mb:
            z_l, z_r = self._mb.observe(self._vision(obs.image))
            phi = cx.mb_modulation(z_l, z_r)
            if self._beta is not None:
                phi = cx.lowpass(self._phi, phi, self._beta)
            self._phi = phi

        gx, gy = self._goal
        if cx.within_radius(obs.x, obs.y, gx, gy, self._radius):
            self._escape = None
            return StepOutput(0.0, 0.0, "stop", z_l, z_r, phi, "stop", (0, 0))

        dan = [0, 0]
        if self._uses_escape:
            if obs.collision_hit:
                side, self._escape = cx.plan_escape(
                    t, obs.collision_direction, sigma, self._motor,
                    self.settings.tau_c_velocity, self.settings.discrete_turn_deg)
                dan[side] = 1  # ipsilateral: punishment
            elif self._escape is not None and t - self._escape.t_c >= self._escape.tau_c:
                dan[1 - self._escape.side] = 1  # contralateral: punishment removed
                self._escape = None

        esc = self._escape
        if esc is not None:
            theta = cx.escape_target(esc.gamma_c, esc.gamma_e, t - esc.t_c, esc.tau_c,
                                     self._profile, self._motor)
            mode = "escape"
        else:
            theta = cx.goal_direction(obs.x, obs.y, gx, gy)
            mode = "goal"
        dsigma = cx.steering_error(theta, sigma, phi)

        if self._motor == "velocity":
            linear, angular = cx.motor_velocity(dsigma)
            action = None
        else:
            action = cx.motor_discrete(dsigma, self._turn)
            if self._filter_actions:
                action = cx.filter_discrete_action(action, self._last_action, self._action_run)
                self._action_run = self._action_run + 1 if action == self._last_action else 1
                self._last_action = action
            linear, angular = _DISCRETE_COMMAND[action]

        learned = (0, 0)
        if self._uses_mb and (dan[LEFT] or dan[RIGHT]):
            learned = (
                int(bool(dan[LEFT]) and self._mb.learn(LEFT, self._tau_d)),
                int(bool(dan[RIGHT]) and self._mb.learn(RIGHT, self._tau_d)),
            )
        return StepOutput(linear, angular, action, z_l, z_r, phi, mode, learned)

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
