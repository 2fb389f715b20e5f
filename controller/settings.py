"""Settings of the MB-CX agent (docs/model.md, all sections; paper Table S1).

One frozen dataclass, validated on construction. ``AgentSettings.from_mapping`` is the
edge where the wire's optional ``EpisodeStart.agent`` dict comes in: every key and value
is checked and a bad one raises ``ValueError`` naming the field, what was expected and
what came.

Variants are settings, not subclasses (STYLE.md 2):

=========  =====================================================================
variant    behaviour (docs/model.md "Ablations")
=========  =====================================================================
``full``   odometry + collision escape + mushroom body (learning, φ modulation)
``A1``     odometry only: θ = θ*, no escape, no MB (no vision work at all)
``A2``     odometry + collision escape; MB off: φ = 0, no learning, no vision
=========  =====================================================================

Profiles (``controller/profiles.py`` has the rule-by-rule table). ``profile="published"`` (the
default) is the authors' released implementation, per frame; ``profile="paper"`` the paper's
text; ``profile="mbcx"`` the project's own (the published rules plus the choices of ours that
measured better, each on its robot). Every rule is also a setting of its own whose default ``None`` means "as the profile says
for this motor"; a value overrides the profile for that rule only. ``for_motor(motor)`` returns
the settings with every rule filled in, which is what the agent runs; ``overrides(motor)`` names
the rules that differ from the profile (recorded with every run).

The paper's OL variant is ``consolidation="unconditional"``; its CP variant is
``consolidation="unconditional", keep_best_checkpoint=True`` (the best trial is reported,
see ``memory_consolidation.BestCheckpoint``).

Escape shapes (``escape_shape``; docs/model.md "Central complex"; rules 3 and V5), for an escape
of n frames, j = 0..n−1:

- ``approach`` (the paper's text): the temporary target θ' starts at γ_c and moves linearly
  towards the tangent γ_e, θ'_j = γ_c + (j/n)·wrap(γ_e − γ_c), so it approaches γ_e but never
  quite reaches it ("gradually changes towards (not necessarily reach)").
- ``tangent`` (the authors' Habitat code, rule 3): θ' = γ_e from the first escape frame (the turn
  is still gradual because the robot turns 10° a frame).
- ``reach`` (the authors' iGibson code, rule V5): from γ_c to γ_e, reaching γ_e on the last
  frame, θ'_j = γ_e + wrap(γ_c − γ_e)·(n−1−j)/(n−1) (with ``escape_countdown="tau_c_plus_one"``
  n = τ_c + 1 = 16).

Legacy rule values, spelt by their source (``"published"``, ``"paper"``), and the legacy name
``escape_profile`` are read as today's (`LEGACY_VALUES`, `LEGACY_ESCAPE_SHAPES`), so that an old
``--agent`` setting, run.json or trial line means what it meant.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

from controller import profiles
from protocol.motors import DISCRETE_MODE, VELOCITY_MODE, motor_kind

VARIANTS = ("full", "A1", "A2")
PROFILES = profiles.PROFILES
CONSOLIDATION_POLICIES = ("selective", "revert", "unconditional")
ESCAPE_SHAPES = ("approach", "tangent", "reach")
ACTION_FILTERS = ("none", "break_turn_loops")
ESCAPE_COUNTDOWNS = ("tau_c", "tau_c_plus_one")
ESCAPE_END_LEARNING = ("first_goal_frame", "last_escape_frame")
PN_MAPPINGS = ("squared", "uint8_wrap", "signed")
LEARNING_EVENTS = ("every_collision", "mode_edges")
ESCAPE_END_SIDES = ("contralateral", "steering_error", "goal_side")
TANGENT_FORMULAS = ("perpendicular", "authors")
HEAD_ON_SIDES = ("push", "goal_side", "alternate")

# Legacy rule values, spelt by their source: (setting, legacy value) -> today's value.
LEGACY_VALUES: dict[tuple[str, Any], str] = {
    ("pn_mapping", "published"): "uint8_wrap",
    ("discrete_action_filter", "published"): "break_turn_loops",
    ("escape_countdown", "paper"): "tau_c",
    ("escape_countdown", "published"): "tau_c_plus_one",
    ("escape_end_learning", "paper"): "first_goal_frame",
    ("escape_end_learning", "published"): "last_escape_frame",
    ("learning_events", "paper"): "every_collision",
}
# `escape_profile`, the legacy name of `escape_shape`: its "published" names the authors' shape of each mode.
LEGACY_ESCAPE_SHAPES: dict[Any, dict[str, str]] = {
    "paper": {DISCRETE_MODE: "approach", VELOCITY_MODE: "approach"},
    "published": {DISCRETE_MODE: "tangent", VELOCITY_MODE: "reach"},
}

LEFT = 0  # index of the left MBON / DAN / row of W
RIGHT = 1  # index of the right MBON / DAN / row of W

ARENA_RULES = ("n_kc", "k")  # rules that size the arena


@dataclasses.dataclass(frozen=True)
class AgentSettings:
    """Every tunable of the agent, with units. ``None`` = as ``profile`` says for the motor."""

    variant: str = "full"  # "full" | "A1" | "A2"  (docs/model.md "Ablations")
    profile: str = "published"  # "published" | "paper" | "mbcx" (controller/profiles.py)
    keep_best_checkpoint: bool = False  # CP: keep the weights of the best-SPL trial
    n_pn: int = 1089  # [neurons] projection neurons = image_side²
    pn_per_kc: float = 10.0  # [PNs] mean PN inputs per KC: M ~ Bernoulli(pn_per_kc / n_pn)
    alpha: float = 1.0  # [1] learning rate of the depression, 0 < α ≤ 1
    tau_c_velocity: int = 15  # [frames] escape duration, velocity motor
    dog_sigma_centre: float = 1.0  # [px of the input frame] DoG centre Gaussian σ
    dog_sigma_surround: float = 2.0  # [px of the input frame] DoG surround Gaussian σ
    image_side: int = 33  # [px] side of the downsampled PN image
    seed: int = 0  # [1] seed of the PN→KC connectivity draw
    discrete_turn_deg: float = 10.0  # [deg] discrete robot's turn a frame (motor, τ_c formula)
    # ---- rules (controller/profiles.py; None = the profile's value for the motor) -------------
    n_kc: int | None = None  # [neurons] Kenyon cells (V7: 32000, or 10000 on the velocity robot)
    k: int | None = None  # [KCs] winners of the kWTA (1 % of n_kc)
    tau_d: int | None = None  # [frames] view-to-DAN delay (1 discrete; 6 paper / 5 published velocity)
    # "selective" (eq. 6) | "revert" (rule 10, weight snapshots) | "unconditional" (OL; V1)
    consolidation: str | None = None
    discrete_action_filter: str | None = None  # rule 1: "none" | "break_turn_loops" (central_complex.filter_discrete_action)
    phi_lowpass: float | None = None  # [1] rule 2: β of φ ← β·φ + (1−β)·φ_new; 0 = off
    escape_shape: str | None = None  # rules 3 / V5: "approach" | "tangent" | "reach" (module docstring)
    glancing_escape: bool | None = None  # rule 4: K ≤ 0 still steers one frame to the tangent
    escape_countdown: str | None = None  # rule 5 / V5: "tau_c" (n = τ_c frames) | "tau_c_plus_one" (n = τ_c + 1, K exact)
    depress_before_read: bool | None = None  # rule 6: learn, then read z, within a frame
    escape_end_learning: str | None = None  # rule 7: learn the escape's end at its "first_goal_frame" | "last_escape_frame"
    compass_float32: bool | None = None  # rule 8: the goal bearing in float32, as Habitat's sensor
    pn_mapping: str | None = None  # rule 9 / V8: "squared" | "uint8_wrap" | "signed" (controller/vision.py)
    learning_events: str | None = None  # V2: "every_collision" | "mode_edges"
    escape_end_side: str | None = None  # V3: "contralateral" | "steering_error" | "goal_side" (bearing alone)
    history_padding: bool | None = None  # V4: views before the first are the first view
    tangent_formula: str | None = None  # V5 (a bug of theirs): "perpendicular" | "authors"
    phi_during_escape: bool | None = None  # V5: φ added to the escape target
    phi_goal_behind_flip: bool | None = None  # V6: φ changes sign when the goal is behind
    head_on_side: str | None = None  # M1: a head-on push's side: "push" (the tie's) | "goal_side" (escape to the goal's side) | "alternate" (agent.py)

    def __post_init__(self) -> None:
        _check_choice("variant", self.variant, VARIANTS)
        _check_choice("profile", self.profile, PROFILES)
        _check_bool("keep_best_checkpoint", self.keep_best_checkpoint)
        _check_int("n_pn", self.n_pn, lo=1)
        _check_int("image_side", self.image_side, lo=1, hi=181)  # 181² < 32767 (int16 maps)
        if self.n_pn != self.image_side**2:
            raise ValueError(
                f"n_pn: expected image_side² = {self.image_side**2}, got {self.n_pn}"
            )
        _check_float("pn_per_kc", self.pn_per_kc, lo=0.0, lo_open=True, hi=float(self.n_pn))
        _check_float("alpha", self.alpha, lo=0.0, lo_open=True, hi=1.0)
        _check_int("tau_c_velocity", self.tau_c_velocity, lo=1, hi=10000)
        _check_float("dog_sigma_centre", self.dog_sigma_centre, lo=0.0, lo_open=True, hi=100.0)
        _check_float("dog_sigma_surround", self.dog_sigma_surround, lo=0.0, lo_open=True, hi=100.0)
        if not self.dog_sigma_surround > self.dog_sigma_centre:
            raise ValueError(
                "dog_sigma_surround: expected > dog_sigma_centre "
                f"({self.dog_sigma_centre}), got {self.dog_sigma_surround}"
            )
        _check_int("seed", self.seed, lo=0, hi=2**63 - 1)
        _check_float("discrete_turn_deg", self.discrete_turn_deg, lo=0.0, lo_open=True, hi=180.0)
        # rules: checked when given
        if self.n_kc is not None:
            _check_int("n_kc", self.n_kc, lo=1)
        if self.k is not None:
            _check_int("k", self.k, lo=1, hi=self.n_kc)
        if self.tau_d is not None:
            _check_int("tau_d", self.tau_d, lo=0, hi=1000)
        for name, choices in (("consolidation", CONSOLIDATION_POLICIES),
                              ("discrete_action_filter", ACTION_FILTERS),
                              ("escape_shape", ESCAPE_SHAPES),
                              ("escape_countdown", ESCAPE_COUNTDOWNS),
                              ("escape_end_learning", ESCAPE_END_LEARNING),
                              ("pn_mapping", PN_MAPPINGS),
                              ("learning_events", LEARNING_EVENTS),
                              ("escape_end_side", ESCAPE_END_SIDES),
                              ("tangent_formula", TANGENT_FORMULAS),
                              ("head_on_side", HEAD_ON_SIDES)):
            value = getattr(self, name)
            if isinstance(value, str) and (name, value) in LEGACY_VALUES:
                raise ValueError(f"{name}: {value!r} is the legacy spelling of {LEGACY_VALUES[name, value]!r}"
                                 f" (from_mapping reads it); expected one of {list(choices)}")
            if value is not None:
                _check_choice(name, value, choices)
        for name in ("glancing_escape", "depress_before_read", "compass_float32", "history_padding",
                     "phi_during_escape", "phi_goal_behind_flip"):
            if getattr(self, name) is not None:
                _check_bool(name, getattr(self, name))
        if self.phi_lowpass is not None:
            _check_float("phi_lowpass", self.phi_lowpass, lo=0.0, hi=1.0, hi_open=True)
        if self.tangent_formula == "authors" and self.head_on_side not in (None, "push"):
            raise ValueError(f"head_on_side: {self.head_on_side!r} takes the perpendicular tangent of the side it"
                             " chooses; with tangent_formula 'authors' only 'push' applies")

    # -- profiles ----------------------------------------------------------------------------
    def for_motor(self, motor: str) -> AgentSettings:
        """These settings with every rule filled in for ``motor`` (what the agent runs).

        Raises ``ValueError`` when the filled-in values do not fit together (e.g. k > n_kc).
        """
        mode = motor_kind(motor).mode
        given = {rule: getattr(self, rule) for rule in profiles.RULES}
        return dataclasses.replace(self, **profiles.resolve(self.profile, mode, given))

    def overrides(self, motor: str) -> dict[str, Any]:
        """The rules set here to a value other than the profile's for ``motor``."""
        mode = motor_kind(motor).mode
        return {rule: getattr(self, rule) for rule in profiles.RULES
                if getattr(self, rule) is not None
                and getattr(self, rule) != profiles.profile_value(self.profile, mode, rule)}

    def describe(self, motor: str) -> dict[str, Any]:
        """What a run records (a flat settings map): the variant, the profile and every rule set
        to another value than the profile's for ``motor``."""
        return {"variant": self.variant, "profile": self.profile, **self.overrides(motor)}

    def rule(self, name: str) -> Any:
        """A filled-in rule's value (``for_motor`` first); ``ValueError`` if still unset."""
        value = getattr(self, name)
        if value is None:
            raise ValueError(f"{name}: not filled in; call for_motor(motor) first")
        return value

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
        """τ_d [frames] on a motor kind (the rule ``tau_d`` filled in for it)."""
        return int(self.for_motor(motor).tau_d)  # type: ignore[arg-type]

    def history_length(self) -> int:
        """Views the MB's history must hold (τ_d + 1), the settings filled in."""
        return self.rule("tau_d") + 1

    # -- mapping round trip (the wire's EpisodeStart.agent) -----------------------
    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any] | None, motor: str | None = None) -> AgentSettings:
        """Build settings from a plain mapping; missing keys take defaults. Legacy rule names and
        values are read as today's (`current_names`; ``motor`` for the one that needs it).

        Raises ``ValueError`` naming the first unknown key or bad field.
        """
        if mapping is None:
            return cls()
        if not isinstance(mapping, Mapping):
            raise ValueError(f"agent: expected a mapping, got {type(mapping).__name__}")
        mapping = current_names(mapping, motor)
        names = {f.name for f in dataclasses.fields(cls)}
        for key in mapping:
            if not isinstance(key, str) or key not in names:
                raise ValueError(f"{key!r}: unknown agent setting; expected one of {sorted(names)}")
        return cls(**dict(mapping))

    def to_mapping(self) -> dict[str, Any]:
        """Plain dict (JSON/msgpack-ready) that ``from_mapping`` turns back into ``self``."""
        return dataclasses.asdict(self)


def current_names(mapping: Mapping[str, Any], motor: str | None = None) -> dict[str, Any]:
    """`mapping` (agent settings, e.g. a run's overrides) with legacy rule values and the legacy
    ``escape_profile`` in today's spelling (`LEGACY_VALUES`, `LEGACY_ESCAPE_SHAPES`). The legacy
    escape value "published" names a shape per command mode: ``motor`` says which (ValueError when
    it is needed and not given)."""
    new = {k: LEGACY_VALUES.get((k, v), v) if isinstance(v, str) else v for k, v in mapping.items()
           if k != "escape_profile"}
    if "escape_profile" in mapping:
        old = mapping["escape_profile"]
        if mapping.get("escape_shape") is not None:
            raise ValueError("escape_profile: the old name of escape_shape; give one of them")
        shapes = LEGACY_ESCAPE_SHAPES.get(old) if isinstance(old, str) else None
        if shapes is None:
            raise ValueError(f"escape_profile: renamed escape_shape, expected one of {list(ESCAPE_SHAPES)}, got {old!r}")
        if motor is None and len(set(shapes.values())) > 1:
            raise ValueError(f"escape_profile {old!r}: renamed escape_shape, and this value names one shape per"
                             f" robot: write escape_shape {shapes[DISCRETE_MODE]!r} (discrete mode) or"
                             f" {shapes[VELOCITY_MODE]!r} (velocity mode)")
        new["escape_shape"] = shapes[motor_kind(motor).mode] if motor is not None else shapes[DISCRETE_MODE]
    return new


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
