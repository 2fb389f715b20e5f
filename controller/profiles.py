"""The model's named profiles, rule by rule (docs/model.md §10 "Where the authors' released code differs").

``paper``      the paper's text as written (Lu & Webb, §Methods).
``published``  the per-frame rules of the authors' released implementation, which produced the
               paper's figures, and nothing else: their Habitat code on the discrete robot, their
               iGibson code on the velocity robot, each rule as that code has it. The default
               (docs/model.md §10 says why these rules, not the text, make the model work).
``mbcx``       this project's own profile: ``published`` plus the choices of ours that measured
               better, each on the robot it was measured on and only there. One rule differs:
               the discrete robot's PN mapping is ``"squared"``; the velocity robot keeps the
               authors' ``"signed"`` (the measurements behind both: docs/model-choices.md
               "The project's profile").

Each rule is one setting of ``AgentSettings`` (``None`` there means "as the profile says"), so an
ablation can switch one rule at a time. A profile gives every rule a value per command mode
(`protocol.motors`), because the authors wrote one implementation per simulator: Habitat's for the
robot driven by discrete actions, iGibson's for the one driven by velocities. A motor kind runs the
rules of its mode. The table below is plain data; ``resolve``
turns a profile, a motor and the overrides into the effective values.

=======================  =========  ==================  ==================  ==================  ============
setting                  rule       paper (both)        published discrete  published velocity  mbcx differs
=======================  =========  ==================  ==================  ==================  ============
discrete_action_filter   1          "none"              "break_turn_loops"  "none"
phi_lowpass              2          0.0 (off)           0.95                0.0
escape_shape             3, V5      "approach"          "tangent"           "reach"
glancing_escape          4          False               True                False
escape_countdown         5, V5      "tau_c"             "tau_c_plus_one"    "tau_c_plus_one"
depress_before_read      6          False               True                False
escape_end_learning      7          "first_goal_frame"  "last_escape_frame" "first_goal_frame"
compass_float32          8          False               True                False
pn_mapping               9, V8      "squared"           "uint8_wrap"        "signed"            discrete:
                                                                                                "squared"
consolidation            10, V1     "selective"         "revert"            "unconditional"
learning_events          V2         "every_collision"   "every_collision"   "mode_edges"
escape_end_side          V3         "contralateral"     "contralateral"     "steering_error"
tau_d                    V4         1 / 6               1                   5
history_padding          V4         False               False               True
tangent_formula          V5 (bug)   "perpendicular"     "perpendicular"     "perpendicular"
phi_during_escape        V5         True                True                False
phi_goal_behind_flip     V6         False               False               True
n_kc, k                  V7         32000, 320          32000, 320          10000, 100
head_on_side             M1         "push"              "push"              "push"
=======================  =========  ==================  ==================  ==================  ============

``tangent_formula`` "authors" reproduces a mistake in their iGibson code (V5): a switch, off in
every profile. ``head_on_side`` (M1) is a switch of ours, not the authors': a bumper zone reports its
centre, so every contact on a centre zone is the exact head-on tie, which "push" books on the right
(an escape to the left, central_complex.py); "goal_side" escapes towards the goal, "alternate" turns
the other way at each head-on hit. Neither measured better (docs/model-choices.md "M1"), so every
profile keeps "push". How a trial is scored (e.g. the velocity robot's end of a trial, V11) is not a rule
of the model but of the task the run names (`simhost/task/tasks.py`).
"""

from __future__ import annotations

import types
from typing import Any, Mapping

from protocol.motors import COMMAND_MODES, DISCRETE_MODE, VELOCITY_MODE

PROFILES = ("published", "paper", "mbcx")

# The rules' values, per profile and motor (read-only; see the module table).
_PAPER: dict[str, Any] = {
    "discrete_action_filter": "none",
    "phi_lowpass": 0.0,
    "escape_shape": "approach",
    "glancing_escape": False,
    "escape_countdown": "tau_c",
    "depress_before_read": False,
    "escape_end_learning": "first_goal_frame",
    "compass_float32": False,
    "pn_mapping": "squared",
    "consolidation": "selective",
    "learning_events": "every_collision",
    "escape_end_side": "contralateral",
    "history_padding": False,
    "tangent_formula": "perpendicular",
    "phi_during_escape": True,
    "phi_goal_behind_flip": False,
    "head_on_side": "push",
    "n_kc": 32000,
    "k": 320,
}
_PUBLISHED: Mapping[str, Mapping[str, Any]] = types.MappingProxyType({
    DISCRETE_MODE: types.MappingProxyType({
        **_PAPER, "tau_d": 1,
        "discrete_action_filter": "break_turn_loops",  # rule 1
        "phi_lowpass": 0.95,  # rule 2
        "escape_shape": "tangent",  # rule 3: the tangent itself, from the collision frame
        "glancing_escape": True,  # rule 4
        "escape_countdown": "tau_c_plus_one",  # rule 5: K + 1 frames, K in floating point
        "depress_before_read": True,  # rule 6
        "escape_end_learning": "last_escape_frame",  # rule 7
        "compass_float32": True,  # rule 8
        "pn_mapping": "uint8_wrap",  # rule 9: uint8 with wrap-around
        "consolidation": "revert",  # rule 10: weight snapshots
    }),
    VELOCITY_MODE: types.MappingProxyType({
        **_PAPER,
        "consolidation": "unconditional",  # V1: no consolidation, learning accumulates
        "learning_events": "mode_edges",  # V2
        "pn_mapping": "signed",  # V8: the signed float DoG
        "escape_end_side": "steering_error",  # V3: the sign of the whole steering error
        "tau_d": 5, "history_padding": True,  # V4
        "escape_shape": "reach", "escape_countdown": "tau_c_plus_one",  # V5: 16 frames
        "phi_during_escape": False,  # V5
        "phi_goal_behind_flip": True,  # V6
        "n_kc": 10000, "k": 100,  # V7
    }),
})
# The project's own profile: the published rules, with the choices of ours that measured better on
# the robot they were measured on (docs/model-choices.md "The project's profile").
_MBCX_CHOICES: Mapping[str, Mapping[str, Any]] = types.MappingProxyType({
    DISCRETE_MODE: types.MappingProxyType({"pn_mapping": "squared"}),
    VELOCITY_MODE: types.MappingProxyType({}),  # signed, as published: squared did not measure better here
})
_TABLE: Mapping[str, Mapping[str, Mapping[str, Any]]] = types.MappingProxyType({
    "paper": types.MappingProxyType({
        DISCRETE_MODE: types.MappingProxyType({**_PAPER, "tau_d": 1}),
        VELOCITY_MODE: types.MappingProxyType({**_PAPER, "tau_d": 6}),
    }),
    "published": _PUBLISHED,
    "mbcx": types.MappingProxyType({
        mode: types.MappingProxyType({**_PUBLISHED[mode], **_MBCX_CHOICES[mode]}) for mode in COMMAND_MODES}),
})

RULES: tuple[str, ...] = tuple(_TABLE["paper"][DISCRETE_MODE])  # every rule's setting name


def profile_value(profile: str, mode: str, rule: str) -> Any:
    """The value ``profile`` gives ``rule`` under command mode ``mode`` (KeyError for an unknown name)."""
    return _TABLE[profile][mode][rule]


def resolve(profile: str, mode: str, overrides: Mapping[str, Any]) -> dict[str, Any]:
    """Effective value of every rule: the override where one is given (not None), else the
    profile's under this command mode."""
    table = _TABLE[profile][mode]
    return {rule: (overrides[rule] if overrides.get(rule) is not None else table[rule])
            for rule in RULES}
