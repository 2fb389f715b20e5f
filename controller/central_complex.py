"""Central complex (CX) steering: pure functions (MODEL.md "Central complex (CX) steering";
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

from controller.settings import LEFT, RIGHT

TWO_PI = 2.0 * math.pi
HALF_PI = 0.5 * math.pi
_DEG_EPS = 1e-9  # [deg] guards floor() against radian→degree rounding (e.g. 109.999…)


def wrap_angle(a: float) -> float:
    """Wrap an angle [rad] to (−π, π]."""
    r = math.remainder(a, TWO_PI)  # in [−π, π]
    return math.pi if r == -math.pi else r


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
    if wrap_angle(gamma_c - sigma) >= 0.0:
        return wrap_angle(gamma_c - HALF_PI)
    return wrap_angle(gamma_c + HALF_PI)


def discrete_escape_frames(gamma_c: float, sigma: float, turn_deg: float = 10.0) -> int:
    """τ_c = 2⌊(|γ_c − σ| − 90°) / turn⌋ frames for the discrete robot, 0 = no escape."""
    rel_deg = abs(math.degrees(wrap_angle(gamma_c - sigma)))
    return max(0, 2 * math.floor((rel_deg - 90.0) / turn_deg + _DEG_EPS))


def escape_target(
    gamma_c: float, gamma_e: float, j: int, tau_c: int, profile: str, motor: str
) -> float:
    """θ'_j [rad] for escape frame j ∈ [0, τ_c) (see ``AgentSettings`` escape profiles).

    paper:     θ'_j = γ_c + (j/τ_c)·wrap(γ_e − γ_c)        (approaches γ_e, never reaches)
    published: discrete θ'_j = γ_e;  velocity θ'_j = γ_c + (j/(τ_c−1))·wrap(γ_e − γ_c)
    """
    delta = wrap_angle(gamma_e - gamma_c)  # ±π/2
    if profile == "paper":
        return wrap_angle(gamma_c + delta * j / tau_c)
    if motor == "discrete":
        return gamma_e
    if tau_c <= 1:
        return gamma_e
    return wrap_angle(gamma_c + delta * j / (tau_c - 1))


@dataclasses.dataclass(frozen=True)
class EscapePlan:
    """One escape, fixed at the collision frame t_c (trial frame index)."""

    t_c: int  # [frame] collision frame within the trial
    gamma_c: float  # [rad, world] push direction, away from the obstacle
    gamma_e: float  # [rad, world] tangent the target moves towards
    tau_c: int  # [frames] escape duration (> 0)
    side: int  # LEFT or RIGHT: side of the obstacle (ipsilateral DAN)


def plan_escape(
    t_c: int, gamma_c: float, sigma: float, motor: str, tau_c_velocity: int, turn_deg: float
) -> tuple[int, EscapePlan | None]:
    """Side of the collision and the escape it starts (None when τ_c ≤ 0)."""
    side = collision_side(gamma_c, sigma)
    if motor == "velocity":
        tau_c = tau_c_velocity
    else:
        tau_c = discrete_escape_frames(gamma_c, sigma, turn_deg)
    if tau_c <= 0:
        return side, None
    return side, EscapePlan(t_c, wrap_angle(gamma_c), escape_tangent(gamma_c, sigma), tau_c, side)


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
