"""Result files written by earlier versions, read as this version writes them.

A results directory (`results_log.py`) keeps the names of the day it was written. When a field or a
value is renamed, the old spelling is translated here, once, as a file is read: every reader of
trial lines, paths and run.json (`results_log.read_lines`, `read_paths`, `read_run`, `ResultsLog`,
the report, `recheck`) sees today's names, and the committed results under docs/results-data stay
as they were written. `migrate_line` and `migrate_run` are the identity on what is written today.

=====================================  =====================================================
was                                    is
=====================================  =====================================================
``robot`` (the motor kind)             ``motor``
``velocity_profile``: published|scaled ``chassis``: freight|puck (the velocity robot's build)
run.json ``velocity_robot``            ``chassis``
run.json ``grid``: published|paper     ``axes`` | ``product`` (the sweep's cells)
rule values spelt by their source      what they do (`controller.settings.LEGACY_VALUES`),
(``"published"``, ``"paper"``)         in ``overrides``, run.json ``agent`` and ``profile``
=====================================  =====================================================

Fields added since, on lines written before them, take the value those lines implied
(`ADDED_FIELDS`, `ADDED_RUN_FIELDS`, and the trial's task and chassis: `_implied`).
"""

from __future__ import annotations

from typing import Any

from controller.settings import current_names

RENAMED_KEYS: dict[str, str] = {"robot": "motor", "velocity_profile": "chassis", "velocity_robot": "chassis"}
RENAMED_VALUES: dict[str, dict[Any, Any]] = {
    "chassis": {"published": "freight", "scaled": "puck"},
    "grid": {"published": "axes", "paper": "product"},
}
LEGACY_IMAGE_SIZE = 64  # [px] every frame before `--size` (and lines at this size did not say it)
# Trial-line fields added after the first results, with the value every earlier line implied: the
# linear channel's noise (no noise before it existed), the camera (TinyRenderer before the GL camera).
# "senses": {} is the ideal senses (the truth), all there was before bodies had senses
ADDED_FIELDS: dict[str, Any] = {"sigma_v": 0.0, "bias_v": 0.0, "renderer": "tiny", "image_size": LEGACY_IMAGE_SIZE,
                                "senses": {}}
ADDED_RUN_FIELDS: dict[str, Any] = {"renderer": "tiny", "image_size": LEGACY_IMAGE_SIZE, "senses": {}}


def _renamed(d: dict[str, Any]) -> dict[str, Any]:
    new = {}
    for key, value in d.items():
        key = RENAMED_KEYS.get(key, key)
        values = RENAMED_VALUES.get(key)
        new[key] = values.get(value, value) if values is not None and isinstance(value, str) else value
    return new


def _agent(mapping: dict[str, Any], motor: str | None) -> dict[str, Any]:
    """Agent settings (or overrides) in today's rule names; kept as written where an old value is
    ambiguous without the motor."""
    try:
        return current_names(mapping, motor)
    except ValueError:
        return dict(mapping)


# The task a trial was scored by before runs named their task, by (motor, whether its profile was
# the paper's); the discrete robot's build before lines named it (it never had another).
LEGACY_TASKS: dict[tuple[str, bool], str] = {("discrete", False): "habitat", ("discrete", True): "habitat",
                                             ("velocity", False): "igibson_authors", ("velocity", True): "igibson"}
LEGACY_CHASSIS: dict[str, str] = {"discrete": "cylinder"}
LEGACY_MOTORS: dict[str, str] = {"conformance": "discrete", "sweep": "velocity"}  # before run.json named its motor


def _task_of(motor: str | None, profile: str | None) -> str | None:
    return LEGACY_TASKS.get((motor or "", profile == "paper"))


def _implied(line: dict[str, Any], run: dict[str, Any] | None) -> dict[str, Any]:
    """The chassis and the task a line written before they were recorded implies. The discrete
    robot was always Habitat's cylinder, scored by Habitat's stop; the velocity robot's task is
    known from lines of runs that name their renderer (made after the authors' trial end, V11, was
    the published profiles' rule): the paper's profile scored by the centre alone."""
    motor = line.get("motor")
    implied: dict[str, Any] = {}
    if motor in LEGACY_CHASSIS:
        implied["chassis"] = LEGACY_CHASSIS[motor]
    known = motor in LEGACY_CHASSIS or (run is not None and "renderer" in run and "profile" in line)
    if known and _task_of(motor, line.get("profile")) is not None:
        implied["task"] = _task_of(motor, line.get("profile"))
    return implied


def migrate_line(line: dict[str, Any], run: dict[str, Any] | None = None) -> dict[str, Any]:
    """A trial line (or a paths entry) with today's keys and values. `run`: its directory's run.json
    as written, which says the agent a line written before lines named their profile ran."""
    new = _renamed(line)
    if "variant" not in new:  # a paths entry
        return new
    for key, value in ADDED_FIELDS.items():
        new.setdefault(key, value)
    if "profile" not in new and run is not None and "agent" in run:
        agent = _agent(run["agent"], new.get("motor"))
        new["profile"] = agent.get("profile", "published")
        new.setdefault("overrides", {k: v for k, v in agent.items() if k != "profile"})
    if isinstance(new.get("overrides"), dict):
        new["overrides"] = _agent(new["overrides"], new.get("motor"))
    for key, value in _implied(new, run).items():
        new.setdefault(key, value)
    return new


def migrate_run(run: dict[str, Any]) -> dict[str, Any]:
    """A run.json with today's keys and values."""
    new = _renamed(run)
    for key, value in ADDED_RUN_FIELDS.items():
        new.setdefault(key, value)
    if isinstance(new.get("agent"), dict):
        new["agent"] = _agent(new["agent"], None)
    if isinstance(new.get("profile"), dict):  # bench: motor -> the controller's recorded settings
        new["profile"] = {motor: _agent(p, motor) if isinstance(p, dict) else p for motor, p in new["profile"].items()}
        if "task" not in new and "renderer" in run:  # a bench of the GL era, before runs named their task
            new["task"] = {m: _task_of(m, p.get("profile")) for m, p in new["profile"].items() if isinstance(p, dict)}
    if new.get("kind") in ("conformance", "sweep"):
        # the first conformance runs were the discrete robot's and did not name it; sweeps, the velocity robot's
        new.setdefault("motor", LEGACY_MOTORS[new["kind"]])
        if "task" not in new and "renderer" in run:
            new["task"] = _task_of(new["motor"], (new.get("agent") or {}).get("profile"))
    return new
