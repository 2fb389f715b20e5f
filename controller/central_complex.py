"""Central complex (CX) steering: pure functions (docs/model.md §6;
paper §MB-modulated Steering and §Motion Control). Equations are cited by their LaTeX labels
in the paper, which are unambiguous:

    Δσ_t = θ_t − σ_t + φ_t   wrapped to (−π, π]                      eq:angle2rotate
    φ_t  = π (z_L − z_R)                                              eq:mb-modulation

All angles are radians in one fixed world frame, counter-clockwise positive.

Escape geometry. A collision reports γ_c, the direction of the push (pointing away from the
obstacle). Relative to the heading σ_{t_c} let ρ = wrap(γ_c − σ_{t_c}).

- Side: ρ ≥ 0 means the robot was pushed towards its left, so the obstacle is on its
  **right** (d_R fires at the collision, d_L when the escape ends); ρ < 0: obstacle on
  the left (d_L at the collision, d_R at the end). The obstacle direction γ_c + π gives the
  same answer; the two exact ties (head-on, ρ = π, and from behind, ρ = 0) go to "right".
- Tangent γ_e ⊥ γ_c with |wrap(γ_e − σ)| < π/2: γ_e = γ_c − π/2 when ρ ≥ 0, else
  γ_c + π/2. In the head-on tie this makes the robot escape to its left (γ_e = σ + π/2),
  consistent with booking the obstacle on the right: next time the right MBON is
  depressed, φ > 0, and the robot turns left before touching it.
- Duration τ_c: 15 frames for the velocity robot; for the discrete robot
  τ_c = 2⌊(|ρ| − 90°)/10°⌋ (no escape when ≤ 0). The 10° is the discrete turn per frame.
- Target θ'_j for escape frame j = t − t_c, see ``escape_target``; the escape ends at frame
  t_c + τ_c (the contralateral DAN fires then and θ returns to θ*).
- A new collision during an escape replaces it: a new γ_c, side and τ_c from the new
  heading; the abandoned escape never "ends", so its contralateral DAN does not fire
  (the punishment was not removed).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from controller.settings import LEFT, RIGHT
from protocol.angles import wrap_angle
from protocol.motors import VELOCITY_MODE

HALF_PI = 0.5 * math.pi
_DEG_EPS = 1e-9  # [deg] guards floor() against radian→degree rounding (e.g. 109.999…)
# [rad] |ρ| this close to π is the head-on tie: a bumper zone's centre turned into the world frame
# and back lands within float64 rounding of it; a measured contact direction only rarely does.
HEAD_ON_TOLERANCE = 1e-9


def goal_direction(x: float, y: float, goal_x: float, goal_y: float) -> float:
    """θ*_t [rad]: world direction from the robot (x, y) [m] to the goal [m]."""
    return math.atan2(goal_y - y, goal_x - x)


def within_radius(x: float, y: float, goal_x: float, goal_y: float, radius: float) -> bool:
    """True when the odometry position is within ``radius`` [m] of the goal (stop)."""
    return math.hypot(goal_x - x, goal_y - y) <= radius


def mb_modulation(z_left: float, z_right: float) -> float:
    """φ = π (z_L − z_R) [rad] (eq:mb-modulation): lower z on a side repels from that side."""
    return math.pi * (z_left - z_right)


def lowpass(previous: float, new: float, beta: float) -> float:
    """φ ← β·φ + (1−β)·φ_new (published code's filter on φ, β = 0.95 there)."""
    return beta * previous + (1.0 - beta) * new


def steering_error(theta: float, sigma: float, phi: float) -> float:
    """Δσ = wrap(θ − σ + φ) [rad] (eq:angle2rotate).

    Note the model's singularity: with θ = σ and φ = −π (left fully familiar, right fully
    novel) θ − σ + φ = −π wraps to +π, i.e. "turn around", not "turn right".
    """
    return wrap_angle(theta - sigma + phi)


def collision_side(gamma_c: float, sigma: float) -> int:
    """Side of the obstacle, LEFT (0) or RIGHT (1), from the push direction γ_c [rad]."""
    return RIGHT if wrap_angle(gamma_c - sigma) >= 0.0 else LEFT


def escape_tangent(gamma_c: float, sigma: float) -> float:
    """γ_e ⊥ γ_c with |γ_e − σ| < π/2 (ties: the left one, see module docstring) [rad]."""
    return tangent_away_from(gamma_c, collision_side(gamma_c, sigma))


def tangent_away_from(gamma_c: float, side: int) -> float:
    """γ_e ⊥ γ_c turning away from an obstacle on ``side``: obstacle RIGHT → γ_c − π/2 [rad]."""
    return wrap_angle(gamma_c - HALF_PI) if side == RIGHT else wrap_angle(gamma_c + HALF_PI)


def is_head_on(gamma_c: float, sigma: float) -> bool:
    """The push is straight back along the heading (|ρ| = π within ``HEAD_ON_TOLERANCE``): the
    contact gives no side, as every contact on a bumper's centre zone does."""
    return math.pi - abs(wrap_angle(gamma_c - sigma)) <= HEAD_ON_TOLERANCE


def head_on_escape_side(theta_goal: float, sigma: float) -> int | None:
    """``head_on_side="goal_side"`` (rule M1, docs/model-choices.md): the side a head-on
    tie books the obstacle on, opposite the goal's bearing, so that the escape turns towards the
    goal; None when the goal is exactly ahead or behind (the tie's own side stands)."""
    side = goal_side(theta_goal, sigma)
    return None if side is None else 1 - side


def discrete_escape_frames(gamma_c: float, sigma: float, turn_deg: float = 10.0) -> int:
    """τ_c = 2⌊(|γ_c − σ| − 90°) / turn⌋ frames for the discrete robot, 0 = no escape."""
    rel_deg = abs(math.degrees(wrap_angle(gamma_c - sigma)))
    return max(0, 2 * math.floor((rel_deg - 90.0) / turn_deg + _DEG_EPS))


def discrete_escape_countdown(gamma_c: float, sigma: float, turn_deg: float = 10.0) -> int:
    """Rule 5: K = 2⌊(|ρ| − 90°) / turn⌋ in floating point as written (no rounding guard),
    ρ = wrap(γ_c − σ) in degrees; may be ≤ 0 (a glancing hit). An exact head-on hit computed
    through atan2 lands a hair below 180° and gives K = 16."""
    rel_deg = abs(math.degrees(wrap_angle(gamma_c - sigma)))
    return 2 * math.floor((rel_deg - 90.0) / turn_deg)


def authors_tangent(gamma_c: float, sigma: float) -> float:
    """Rule V5's *bug*: the authors' iGibson "tangent" atan2(F_x, F_y) of the push F, turned by
    π when more than 90° from the heading. A true tangent only for axis-aligned pushes [rad]."""
    gamma_e = math.atan2(math.cos(gamma_c), math.sin(gamma_c))
    if abs(wrap_angle(gamma_e - sigma)) > HALF_PI:
        gamma_e = wrap_angle(gamma_e + math.pi)
    return gamma_e


def push_side(gamma_c: float, sigma: float) -> int | None:
    """Rule V2: the MBON a collision depresses from the sign of wrap(γ_c − σ): negative → LEFT,
    positive → RIGHT, exactly 0 → none."""
    rho = wrap_angle(gamma_c - sigma)
    if rho == 0.0:
        return None
    return RIGHT if rho > 0.0 else LEFT


def goal_side(theta_goal: float, sigma: float) -> int | None:
    """Rule V3 read as the goal bearing alone (``escape_end_side="goal_side"``): the side of
    wrap(θ* − σ), as ``steering_side`` with φ = 0."""
    return steering_side(theta_goal, sigma, 0.0)


def steering_side(theta_goal: float, sigma: float, phi: float) -> int | None:
    """Rule V3 (the authors' iGibson code): the MBON depressed at an escape's end from the sign of
    the whole steering error of that frame, wrap(θ* + φ − σ), φ being the MB's modulation with
    the goal-behind flip (V6): positive (target to the left) → LEFT, negative → RIGHT, 0 → none."""
    err = wrap_angle(theta_goal + phi - sigma)
    if err == 0.0:
        return None
    return LEFT if err > 0.0 else RIGHT


def goal_behind_sign(theta_goal: float, sigma: float) -> float:
    """Rule V6: sign(π/2 − |wrap(σ − θ*)|): +1 with the goal ahead, −1 behind, 0 exactly abeam."""
    d = HALF_PI - abs(wrap_angle(sigma - theta_goal))
    return 1.0 if d > 0.0 else (-1.0 if d < 0.0 else 0.0)


def float32_bearing(theta: float, sigma: float) -> float:
    """Rule 8: the bearing wrap(θ − σ) [rad] rounded to float32, as Habitat's compass gives it."""
    return float(np.float32(wrap_angle(theta - sigma)))


def escape_target(gamma_c: float, gamma_e: float, j: int, frames: int, shape: str) -> float:
    """θ'_j [rad] for escape frame j ∈ [0, n), n = ``frames`` (``AgentSettings`` escape shapes).

    approach: θ'_j = γ_c + (j/n)·wrap(γ_e − γ_c)        (approaches γ_e, never reaches; the paper)
    tangent:  θ'_j = γ_e                                 (rule 3)
    reach:    θ'_j = γ_e + wrap(γ_c − γ_e)·(n−1−j)/(n−1), from γ_c at j = 0 to γ_e on the last
              frame (rule V5, n = 16); γ_e when n = 1
    """
    if shape == "approach":
        return wrap_angle(gamma_c + wrap_angle(gamma_e - gamma_c) * j / frames)
    if shape == "tangent" or frames <= 1:
        return gamma_e
    return wrap_angle(gamma_e + wrap_angle(gamma_c - gamma_e) * (frames - 1 - j) / (frames - 1))


@dataclasses.dataclass(frozen=True)
class EscapePlan:
    """One escape, fixed at the collision frame t_c (trial frame index).

    Escape frames are t_c … t_c + frames − 1; goal steering resumes at t_c + frames.
    """

    t_c: int  # [frame] collision frame within the trial
    gamma_c: float  # [rad, world] push direction, away from the obstacle
    gamma_e: float  # [rad, world] tangent the target moves towards
    frames: int  # [frames] escape length n (> 0)
    side: int  # LEFT or RIGHT: side of the obstacle (ipsilateral DAN)


@dataclasses.dataclass(frozen=True)
class EscapeRules:
    """The rules that shape an escape (``AgentSettings`` filled in for a motor)."""

    mode: str  # the motor kind's command mode (protocol.motors): "discrete" | "velocity"
    tau_c_velocity: int  # [frames]
    turn_deg: float  # [deg] discrete turn a frame
    countdown: str  # rule 5 / V5: "tau_c" (n = τ_c) | "tau_c_plus_one" (n = τ_c + 1, K exact)
    glancing: bool  # rule 4: K ≤ 0 still gives a one-frame escape
    tangent: str  # V5: "perpendicular" | "authors"


def escape_length(gamma_c: float, sigma: float, rules: EscapeRules) -> int:
    """n, the escape's frames for a hit with push γ_c at heading σ (0 = no escape)."""
    if rules.mode == VELOCITY_MODE:
        return rules.tau_c_velocity + (1 if rules.countdown == "tau_c_plus_one" else 0)
    if rules.countdown == "tau_c":
        n = discrete_escape_frames(gamma_c, sigma, rules.turn_deg)
    else:
        k = discrete_escape_countdown(gamma_c, sigma, rules.turn_deg)
        n = k + 1 if k > 0 else 0  # the collision frame, then a countdown K … 1
    return n if n > 0 else (1 if rules.glancing else 0)


def plan_escape(t_c: int, gamma_c: float, sigma: float, rules: EscapeRules,
                side: int | None = None) -> EscapePlan | None:
    """The escape a collision at frame t_c starts (None when it has no frames). ``side`` books
    the obstacle on a side other than the push's (the ``head_on_side`` rule; perpendicular
    tangents only)."""
    frames = escape_length(gamma_c, sigma, rules)
    if frames <= 0:
        return None
    if side is None:
        side = collision_side(gamma_c, sigma)
        gamma_e = authors_tangent(gamma_c, sigma) if rules.tangent == "authors" else escape_tangent(gamma_c, sigma)
    else:
        gamma_e = tangent_away_from(gamma_c, side)
    return EscapePlan(t_c, wrap_angle(gamma_c), gamma_e, frames, side)


def motor_discrete(delta_sigma: float, turn_rad: float) -> str:
    """Discrete action: "left" if Δσ ≥ turn, "right" if Δσ ≤ −turn, else "forward"."""
    if delta_sigma >= turn_rad:
        return "left"
    if delta_sigma <= -turn_rad:
        return "right"
    return "forward"


def motor_velocity(delta_sigma: float) -> tuple[float, float]:
    """(v, ω) = (cos Δσ, sin Δσ) ∈ [−1, 1]², ω > 0 counter-clockwise (v < 0: target behind).

    The paper writes −sin for iGibson's clockwise-positive convention; ours is CCW.
    """
    return math.cos(delta_sigma), math.sin(delta_sigma)


TURNS = ("left", "right")


def filter_discrete_action(action: str, last: str | None, run: int, max_run: int = 9) -> str:
    """The published code's discrete action filter (not in the paper; a named option).

    A turn that reverses the previous action's turn becomes "forward", and after `max_run`
    identical turns in a row the next one becomes "forward": in a deterministic discrete
    simulator the MB modulation can otherwise lock the robot into turning left, right, left…
    (docs/investigation/README.md). `last` is the previous action taken, `run` how many times in
    a row it was taken.
    """
    if action in TURNS and last in TURNS:
        if action != last or run >= max_run:
            return "forward"
    return action
