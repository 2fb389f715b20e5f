"""The model's two named profiles, rule by rule (docs/model.md §10 "Where the authors' released code differs").

``paper``      the paper's text as written (Lu & Webb, §Methods).
``published``  the per-frame rules of the authors' released implementation, which produced the
               paper's figures (their Habitat code for the discrete robot, their iGibson code for
               the velocity robot). The default: measured side by side on this project's scenes,
               these rules are what make the model work (docs/model.md).

Each rule is one setting of ``AgentSettings`` (``None`` there means "as the profile says"), so an
ablation can switch one rule at a time. A profile gives every rule a value per motor kind,
because the authors' two implementations differ. The table below is plain data; ``resolve``
turns a profile, a motor and the overrides into the effective values.

=======================  =========  =======================  =======================  =========
setting                  rule       paper (both motors)      published discrete       published
                                                                                      velocity
=======================  =========  =======================  =======================  =========
discrete_action_filter   1          "none"                   "published"              "none"
phi_lowpass              2          0.0 (off)                0.95                     0.0
escape_profile           3, V5      "paper"                  "published"              "published"
glancing_escape          4          False                    True                     False
escape_countdown         5, V5      "paper"                  "published"              "published"
depress_before_read      6          False                    True                     False
escape_end_learning      7          "paper"                  "published"              "paper"
compass_float32          8          False                    True                     False
pn_mapping               9, V8      "squared"                "squared" (measured)     "squared"
consolidation            10, V1     "selective"              "revert"                 "unconditional"
learning_events          V2         "paper"                  "paper"                  "mode_edges"
escape_end_side          V3         "contralateral"          "contralateral"          "goal_side"
tau_d                    V4         1 / 6                    1                        5
history_padding          V4         False                    False                    True
tangent_formula          V5 (bug)   "perpendicular"          "perpendicular"          "perpendicular"
phi_during_escape        V5         True                     True                     False
phi_goal_behind_flip     V6         False                    False                    True
n_kc, k                  V7         32000, 320               32000, 320               10000, 100
=======================  =========  =======================  =======================  =========

``pn_mapping`` of the published profile is the project's measured choice, not the authors'
uint8 mapping (rule 9) or their signed float mapping (V8): both are offered by name; why the
squared mapping is the default at 64 px is in docs/model-choices.md. ``tangent_formula``
"authors" reproduces a mistake in their iGibson code (V5): a switch, off by default.
"""

from __future__ import annotations

import types
from typing import Any, Mapping

PROFILES = ("published", "paper")
MOTORS = ("discrete", "velocity")

# The rules' values, per profile and motor (read-only; see the module table).
_PAPER: dict[str, Any] = {
    "discrete_action_filter": "none",
    "phi_lowpass": 0.0,
    "escape_profile": "paper",
    "glancing_escape": False,
    "escape_countdown": "paper",
    "depress_before_read": False,
    "escape_end_learning": "paper",
    "compass_float32": False,
    "pn_mapping": "squared",
    "consolidation": "selective",
    "learning_events": "paper",
    "escape_end_side": "contralateral",
    "history_padding": False,
    "tangent_formula": "perpendicular",
    "phi_during_escape": True,
    "phi_goal_behind_flip": False,
    "n_kc": 32000,
    "k": 320,
}
_TABLE: Mapping[str, Mapping[str, Mapping[str, Any]]] = types.MappingProxyType({
    "paper": types.MappingProxyType({
        "discrete": types.MappingProxyType({**_PAPER, "tau_d": 1}),
        "velocity": types.MappingProxyType({**_PAPER, "tau_d": 6}),
    }),
    "published": types.MappingProxyType({
        "discrete": types.MappingProxyType({
            **_PAPER, "tau_d": 1,
            "discrete_action_filter": "published",  # rule 1
            "phi_lowpass": 0.95,  # rule 2
            "escape_profile": "published",  # rule 3: the tangent itself, from the collision frame
            "glancing_escape": True,  # rule 4
            "escape_countdown": "published",  # rule 5: K + 1 frames, K in floating point
            "depress_before_read": True,  # rule 6
            "escape_end_learning": "published",  # rule 7
            "compass_float32": True,  # rule 8
            "consolidation": "revert",  # rule 10: weight snapshots
        }),
        "velocity": types.MappingProxyType({
            **_PAPER,
            "consolidation": "unconditional",  # V1: no consolidation, learning accumulates
            "learning_events": "mode_edges",  # V2
            "escape_end_side": "goal_side",  # V3
            "tau_d": 5, "history_padding": True,  # V4
            "escape_profile": "published", "escape_countdown": "published",  # V5: 16 frames
            "phi_during_escape": False,  # V5
            "phi_goal_behind_flip": True,  # V6
            "n_kc": 10000, "k": 100,  # V7
        }),
    }),
})

RULES: tuple[str, ...] = tuple(_TABLE["paper"]["discrete"])  # every rule's setting name


def profile_value(profile: str, motor: str, rule: str) -> Any:
    """The value ``profile`` gives ``rule`` on ``motor`` (KeyError for an unknown name)."""
    return _TABLE[profile][motor][rule]


def resolve(profile: str, motor: str, overrides: Mapping[str, Any]) -> dict[str, Any]:
    """Effective value of every rule: the override where one is given (not None), else the
    profile's for this motor."""
    table = _TABLE[profile][motor]
    return {rule: (overrides[rule] if overrides.get(rule) is not None else table[rule])
            for rule in RULES}
