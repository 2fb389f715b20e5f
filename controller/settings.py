"""Settings of the MB-CX agent (MODEL.md, all sections; paper Table S1).

One frozen dataclass, validated on construction. ``AgentSettings.from_mapping`` is the
edge where the wire's optional ``EpisodeStart.agent`` dict comes in: every key and value
is checked and a bad one raises ``ValueError`` naming the field, what was expected and
what came.

Variants are settings, not subclasses (STYLE.md 2):

=========  =====================================================================
variant    behaviour (MODEL.md "Ablations")
=========  =====================================================================
``full``   odometry + collision escape + mushroom body (learning, φ modulation)
``A1``     odometry only: θ = θ*, no escape, no MB (no vision work at all)
``A2``     odometry + collision escape; MB off: φ = 0, no learning, no vision
=========  =====================================================================

The paper's OL variant is ``consolidation="unconditional"``; its CP variant is
``consolidation="unconditional", keep_best_checkpoint=True`` (the best trial is reported,
see ``memory_consolidation.BestCheckpoint``).

Escape profiles (MODEL.md "Central complex", paper §MB-modulated Steering):

- ``paper``: the temporary target θ' starts at γ_c and moves linearly towards the tangent
  γ_e, θ'_j = γ_c + (j/τ_c)·(γ_e − γ_c) for escape frames j = 0..τ_c−1, so it approaches
  γ_e but never quite reaches it ("gradually changes towards (not necessarily reach)").
  The same rule for both motor kinds.
- ``published``: what MODEL.md records of the authors' code. Discrete motor: θ' = γ_e from
  the first escape frame (the turn is still gradual because the robot turns 10° a frame).
  Velocity motor: linear from γ_c to γ_e, reaching γ_e on the last escape frame,
  θ'_j = γ_c + (j/(τ_c−1))·(γ_e − γ_c).
  The difference matters mostly for the discrete robot: with ``paper`` the first escape
  frames aim almost backwards (at γ_c), so the robot turns towards the push direction;
  with ``published`` it turns straight to the tangent and spends the rest of τ_c moving
  along it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

VARIANTS = ("full", "A1", "A2")
CONSOLIDATION_POLICIES = ("selective", "revert", "unconditional")
ESCAPE_PROFILES = ("paper", "published")
ACTION_FILTERS = ("none", "published")
MOTOR_KINDS = ("velocity", "discrete")

LEFT = 0  # index of the left MBON / DAN / row of W
RIGHT = 1  # index of the right MBON / DAN / row of W

TAU_D_DISCRETE = 1  # [frames] MODEL.md "Mushroom body": τ_d for discrete motion
TAU_D_VELOCITY = 6  # [frames] MODEL.md "Mushroom body": τ_d for velocity motion


@dataclasses.dataclass(frozen=True)
class AgentSettings:
    """Every tunable of the agent, with units. Defaults are the paper's (Table S1)."""

    variant: str = "full"  # "full" | "A1" | "A2"  (MODEL.md "Ablations")
    # "selective" (eq. 6) | "revert" (published code) | "unconditional" (the paper's OL)
    consolidation: str = "selective"
    keep_best_checkpoint: bool = False  # CP: keep the weights of the best-SPL trial
    n_pn: int = 1089  # [neurons] projection neurons = image_side²
    n_kc: int = 32000  # [neurons] Kenyon cells
    pn_per_kc: float = 10.0  # [PNs] mean PN inputs per KC: M ~ Bernoulli(pn_per_kc / n_pn)
    k: int = 320  # [KCs] winners of the kWTA (1 % of n_kc)
    alpha: float = 1.0  # [1] learning rate of the depression, 0 < α ≤ 1
    tau_d: int | None = None  # [frames] view-to-DAN delay; None → 1 (discrete) or 6 (velocity)
    tau_c_velocity: int = 15  # [frames] escape duration, velocity motor
    escape_profile: str = "paper"  # "paper" | "published" (see module docstring)
    phi_lowpass: float | None = None  # [1] β of φ ← β·φ + (1−β)·φ_new; None = off (published: 0.95)
    dog_sigma_centre: float = 1.0  # [px of the input frame] DoG centre Gaussian σ
    dog_sigma_surround: float = 2.0  # [px of the input frame] DoG surround Gaussian σ
    image_side: int = 33  # [px] side of the downsampled PN image
    seed: int = 0  # [1] seed of the PN→KC connectivity draw
    discrete_turn_deg: float = 10.0  # [deg] discrete robot's turn a frame (motor, τ_c formula)
    # "none" (paper) | "published": the published Habitat code's guard against left/right loops
    # (central_complex.filter_discrete_action); discrete motor only
    discrete_action_filter: str = "none"

    def __post_init__(self) -> None:
        _check_choice("variant", self.variant, VARIANTS)
        _check_choice("consolidation", self.consolidation, CONSOLIDATION_POLICIES)
        _check_choice("escape_profile", self.escape_profile, ESCAPE_PROFILES)
        _check_choice("discrete_action_filter", self.discrete_action_filter, ACTION_FILTERS)
        _check_bool("keep_best_checkpoint", self.keep_best_checkpoint)
        _check_int("n_pn", self.n_pn, lo=1)
        _check_int("n_kc", self.n_kc, lo=1)
        _check_int("k", self.k, lo=1, hi=self.n_kc)
        _check_int("image_side", self.image_side, lo=1, hi=181)  # 181² < 32767 (int16 maps)
        if self.n_pn != self.image_side**2:
            raise ValueError(
                f"n_pn: expected image_side² = {self.image_side**2}, got {self.n_pn}"
            )
        _check_float("pn_per_kc", self.pn_per_kc, lo=0.0, lo_open=True, hi=float(self.n_pn))
        _check_float("alpha", self.alpha, lo=0.0, lo_open=True, hi=1.0)
        if self.tau_d is not None:
            _check_int("tau_d", self.tau_d, lo=0, hi=1000)
        _check_int("tau_c_velocity", self.tau_c_velocity, lo=1, hi=10000)
        if self.phi_lowpass is not None:
            _check_float("phi_lowpass", self.phi_lowpass, lo=0.0, hi=1.0, hi_open=True)
        _check_float("dog_sigma_centre", self.dog_sigma_centre, lo=0.0, lo_open=True, hi=100.0)
        _check_float("dog_sigma_surround", self.dog_sigma_surround, lo=0.0, lo_open=True, hi=100.0)
        if not self.dog_sigma_surround > self.dog_sigma_centre:
            raise ValueError(
                "dog_sigma_surround: expected > dog_sigma_centre "
                f"({self.dog_sigma_centre}), got {self.dog_sigma_surround}"
            )
        _check_int("seed", self.seed, lo=0, hi=2**63 - 1)
        _check_float("discrete_turn_deg", self.discrete_turn_deg, lo=0.0, lo_open=True, hi=180.0)

    # -- derived values -------------------------------------------------------------
    @property
    def uses_mb(self) -> bool:
        """True when vision and the mushroom body run (variant ``full`` only)."""
        return self.variant == "full"

    @property
    def uses_escape(self) -> bool:
        """True when collisions start an escape (variants ``full`` and ``A2``)."""
        return self.variant != "A1"

    def tau_d_for(self, motor: str) -> int:
        """τ_d [frames] for a motor kind (MODEL.md "Mushroom body" table)."""
        _check_choice("motor", motor, MOTOR_KINDS)
        if self.tau_d is not None:
            return self.tau_d
        return TAU_D_DISCRETE if motor == "discrete" else TAU_D_VELOCITY

    def max_tau_d(self) -> int:
        """Largest τ_d any motor kind can use; sizes the view history ring once."""
        if self.tau_d is not None:
            return self.tau_d
        return max(TAU_D_DISCRETE, TAU_D_VELOCITY)

    # -- mapping round trip (the wire's EpisodeStart.agent) -----------------------
    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any] | None) -> AgentSettings:
        """Build settings from a plain mapping; missing keys take defaults.

        Raises ``ValueError`` naming the first unknown key or bad field.
        """
        if mapping is None:
            return cls()
        if not isinstance(mapping, Mapping):
            raise ValueError(f"agent: expected a mapping, got {type(mapping).__name__}")
        names = {f.name for f in dataclasses.fields(cls)}
        for key in mapping:
            if not isinstance(key, str) or key not in names:
                raise ValueError(f"{key!r}: unknown agent setting; expected one of {sorted(names)}")
        return cls(**dict(mapping))

    def to_mapping(self) -> dict[str, Any]:
        """Plain dict (JSON/msgpack-ready) that ``from_mapping`` turns back into ``self``."""
        return dataclasses.asdict(self)


def _type_name(value: object) -> str:
    return f"{type(value).__name__} {value!r}"


def _check_choice(name: str, value: object, choices: tuple[str, ...]) -> None:
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"{name}: expected one of {list(choices)}, got {_type_name(value)}")


def _check_bool(name: str, value: object) -> None:
    if not isinstance(value, bool):
        raise ValueError(f"{name}: expected bool, got {_type_name(value)}")


def _check_int(name: str, value: object, lo: int, hi: int | None = None) -> None:
    # bool is an int subclass; True is not a valid count.
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError(f"{name}: expected int, got {_type_name(value)}")
    if value < lo or (hi is not None and value > hi):
        upper = "∞" if hi is None else str(hi)
        raise ValueError(f"{name}: expected int in [{lo}, {upper}], got {value}")


def _check_float(
    name: str,
    value: object,
    lo: float,
    hi: float,
    lo_open: bool = False,
    hi_open: bool = False,
) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{name}: expected number, got {_type_name(value)}")
    v = float(value)
    bad = (
        not math.isfinite(v)
        or (v <= lo if lo_open else v < lo)
        or (v >= hi if hi_open else v > hi)
    )
    if bad:
        left = "(" if lo_open else "["
        right = ")" if hi_open else "]"
        raise ValueError(f"{name}: expected number in {left}{lo}, {hi}{right}, got {value!r}")
