import pytest

from controller.settings import LEGACY_VALUES, AgentSettings
from protocol.motors import motor_kind, motor_names


def test_defaults_are_the_published_profile():
    s = AgentSettings()
    assert s.profile == "published" and s.variant == "full"
    assert (s.n_pn, s.pn_per_kc, s.alpha) == (1089, 10.0, 1.0)
    d, v = s.for_motor("discrete"), s.for_motor("velocity")
    assert (d.n_kc, d.k, d.tau_d, d.consolidation, d.phi_lowpass) == (32000, 320, 1, "revert", 0.95)
    assert (v.n_kc, v.k, v.tau_d, v.consolidation, v.phi_lowpass) == (10000, 100, 5, "unconditional", 0.0)
    assert s.tau_d_for("discrete") == 1 and s.tau_d_for("velocity") == 5
    assert AgentSettings(tau_d=3).tau_d_for("velocity") == 3


def test_paper_profile_is_the_text():
    p = AgentSettings(profile="paper")
    d, v = p.for_motor("discrete"), p.for_motor("velocity")
    assert (d.n_kc, d.k, d.consolidation, d.escape_shape, d.discrete_action_filter) == \
        (32000, 320, "selective", "approach", "none")
    assert (v.n_kc, v.k, v.tau_d) == (32000, 320, 6)
    assert p.tau_d_for("discrete") == 1 and p.tau_d_for("velocity") == 6


def test_every_rule_is_its_own_setting_and_overrides_are_named():
    from controller import profiles

    s = AgentSettings(phi_lowpass=0.5, glancing_escape=False, tau_d=1)
    assert s.overrides("discrete") == {"phi_lowpass": 0.5, "glancing_escape": False}
    assert s.overrides("velocity") == {"phi_lowpass": 0.5, "tau_d": 1}  # V: 0.0, False, 5
    assert s.describe("discrete") == {"variant": "full", "profile": "published",
                                      "phi_lowpass": 0.5, "glancing_escape": False}
    for rule in profiles.RULES:  # each rule is a settings field that defaults to the profile's
        assert getattr(AgentSettings(), rule) is None
        for profile in profiles.PROFILES:
            for motor in motor_names():
                value = profiles.profile_value(profile, motor_kind(motor).mode, rule)
                assert getattr(AgentSettings(profile=profile).for_motor(motor), rule) == value
    with pytest.raises(ValueError, match="not filled in"):
        AgentSettings().rule("tau_d")


def test_published_is_the_authors_code_on_each_robot_and_mbcx_differs_only_where_measured():
    from controller import profiles

    def rules(profile: str, motor: str) -> dict:
        return {r: profiles.profile_value(profile, motor, r) for r in profiles.RULES}

    # rule 9 (their Habitat code: uint8), V8 (their iGibson code: signed float), V3 (steering error)
    assert rules("published", "discrete")["pn_mapping"] == "uint8_wrap"
    assert rules("published", "velocity")["pn_mapping"] == "signed"
    assert rules("published", "velocity")["escape_end_side"] == "steering_error"
    # the project's profile: the squared mapping on the discrete robot, where it was measured; nothing else
    for motor, differs in (("discrete", {"pn_mapping": "squared"}), ("velocity", {})):
        mine, theirs = rules("mbcx", motor), rules("published", motor)
        assert {r: v for r, v in mine.items() if theirs[r] != v} == differs


def test_mapping_round_trip():
    s = AgentSettings(variant="A2", phi_lowpass=0.95, tau_d=2, seed=7, keep_best_checkpoint=True)
    assert AgentSettings.from_mapping(s.to_mapping()) == s
    assert AgentSettings.from_mapping(None) == AgentSettings()
    assert AgentSettings.from_mapping({}) == AgentSettings()


def test_unknown_key_is_named():
    with pytest.raises(ValueError, match="'n_kcs': unknown agent setting"):
        AgentSettings.from_mapping({"n_kcs": 10})


def test_not_a_mapping():
    with pytest.raises(ValueError, match="agent: expected a mapping, got list"):
        AgentSettings.from_mapping([1, 2])  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "mapping, pattern",
    [
        ({"variant": "A3"}, r"variant: expected one of \['full', 'A1', 'A2'\], got str 'A3'"),
        ({"consolidation": 1}, r"consolidation: expected one of .*got int 1"),
        ({"escape_shape": "fancy"}, r"escape_shape: expected one of"),
        ({"escape_profile": "fancy"}, r"escape_profile: renamed escape_shape, expected one of"),
        ({"escape_profile": "published"}, r"escape_profile 'published': renamed escape_shape.*'tangent'.*'reach'"),
        ({"keep_best_checkpoint": 1}, r"keep_best_checkpoint: expected bool, got int 1"),
        ({"n_kc": 10.5}, r"n_kc: expected int, got float 10.5"),
        ({"n_kc": True}, r"n_kc: expected int, got bool True"),
        ({"k": 0}, r"k: expected int in \[1, ∞\], got 0"),
        ({"n_kc": 32000, "k": 40000}, r"k: expected int in \[1, 32000\], got 40000"),
        ({"profile": "habitat"}, r"profile: expected one of \['published', 'paper', 'mbcx'\]"),
        ({"pn_mapping": "cubed"}, r"pn_mapping: expected one of"),
        ({"glancing_escape": 1}, r"glancing_escape: expected bool, got int 1"),
        ({"tangent_formula": "tangent"}, r"tangent_formula: expected one of"),
        ({"alpha": 0.0}, r"alpha: expected number in \(0.0, 1.0\], got 0.0"),
        ({"alpha": float("nan")}, r"alpha: expected number"),
        ({"alpha": "1"}, r"alpha: expected number, got str '1'"),
        ({"tau_d": -1}, r"tau_d: expected int in \[0, 1000\], got -1"),
        ({"tau_c_velocity": 0}, r"tau_c_velocity: expected int in \[1, 10000\]"),
        ({"phi_lowpass": 1.0}, r"phi_lowpass: expected number in \[0.0, 1.0\), got 1.0"),
        ({"n_pn": 1000}, r"n_pn: expected image_side² = 1089, got 1000"),
        ({"dog_sigma_surround": 0.5}, r"dog_sigma_surround: expected > dog_sigma_centre"),
        ({"dog_sigma_centre": -1.0}, r"dog_sigma_centre: expected number in \(0.0"),
        ({"seed": -3}, r"seed: expected int in \[0,"),
        ({"pn_per_kc": 0}, r"pn_per_kc: expected number in \(0.0, 1089.0\], got 0"),
        ({"discrete_turn_deg": 0}, r"discrete_turn_deg: expected number in \(0.0, 180.0\]"),
    ],
)
def test_bad_values_name_the_field(mapping, pattern):
    with pytest.raises(ValueError, match=pattern):
        AgentSettings.from_mapping(mapping)


def test_direct_construction_is_validated_too():
    with pytest.raises(ValueError, match="variant"):
        AgentSettings(variant="OL")


@pytest.mark.parametrize("name, legacy", sorted(LEGACY_VALUES))
def test_legacy_value_built_directly_is_refused_naming_the_new_one(name, legacy):
    today = LEGACY_VALUES[name, legacy]
    assert getattr(AgentSettings.from_mapping({name: legacy}), name) == today  # the mapping translates
    with pytest.raises(ValueError) as caught:
        AgentSettings(**{name: legacy})  # built directly: refused, not silently another rule
    message = str(caught.value)
    assert "\n" not in message and message.startswith(f"{name}: {legacy!r}")
    assert repr(today) in message and "expected one of" in message


def test_bad_motor_is_named():
    with pytest.raises(ValueError, match="motor: expected one of"):
        AgentSettings().tau_d_for("wheels")
