"""One sense at a time (docs/senses.md, "What the senses do to the model"): the full model's success,
SPL and collisions against the size of each sense's error, the other senses ideal; and, at the
robot's `typical` values, each sense alone and all but that one.

The cells are settings (`SenseCell`); a job is one cell on one episode, its lines carry the cell's
senses (`SenseSettings.changes`, in every trial line), and `summarise` groups the lines by them.
Cells with the same settings (an axis' zero, a sense whose typical value is ideal) share their jobs.
Pure: no files, no simulator.
"""

from __future__ import annotations

import dataclasses
import json
import statistics
from dataclasses import dataclass
from typing import Any

from protocol.motors import DISCRETE_MODE, motor_kind
from simhost.senses.actuation import ActuationSettings
from simhost.senses.bumpers import BumperSettings
from simhost.senses.camera import CameraSenseSettings
from simhost.senses.odometry import OdometrySettings
from simhost.senses.settings import SECTIONS, SenseSettings, named_senses


@dataclass(frozen=True)
class SenseCell:
    """One setting of the senses: on an axis (`axis`, `value`), or in the one-in / one-out table."""

    axis: str  # e.g. "odometry scale error [%]"; "alone" | "all but" | "typical" for the table's cells
    value: Any  # the axis' value (a number or a name); the table's: the sense's section
    senses: SenseSettings


def senses_key(changes: dict) -> str:
    """A stable name of a set of senses from its changes from ideal ("ideal" for none)."""
    return json.dumps(changes, sort_keys=True, separators=(",", ":")) if changes else "ideal"


def _dead_reckoning(**fields: Any) -> SenseSettings:
    return SenseSettings(odometry=OdometrySettings(pose="dead_reckoning", heading="gyro", **fields))


def axis_cells(motor: str) -> list[SenseCell]:
    """Each sense's error from none to beyond `typical`, the others ideal."""
    cells = [SenseCell("ideal", "ideal", SenseSettings())]
    cells += [SenseCell("odometry scale error [%]", v, _dead_reckoning(scale=1 + v / 100)) for v in (0, 2, 5, 10)]
    cells += [SenseCell("gyro drift [deg/min]", v, _dead_reckoning(gyro_drift_deg_min=float(v))) for v in (0, 1, 2, 5)]
    cells += [SenseCell("bumper layout", v, SenseSettings(bumpers=BumperSettings(layout=v)))
              for v in ("continuous", "kobuki", "create3")]
    cells += [SenseCell("camera delay [frames]", v, SenseSettings(camera=CameraSenseSettings(delay_frames=v)))
              for v in (0, 1, 2, 4)]
    cells += [SenseCell("pixel noise", v, SenseSettings(camera=CameraSenseSettings(noise=v))) for v in (0.0, 0.05, 0.1, 0.2)]
    if motor_kind(motor).mode == DISCRETE_MODE:
        cells += [SenseCell("LoCoBot noise multiplier", v, SenseSettings(actuation=ActuationSettings(locobot_multiplier=v)))
                  for v in (0.0, 0.25, 0.5, 1.0)]
        cells += [SenseCell("sliding", v, SenseSettings(actuation=ActuationSettings(sliding=v == "on")))
                  for v in ("on", "off")]
    else:
        cells += [SenseCell("command latency [periods]", v, SenseSettings(actuation=ActuationSettings(command_latency=v)))
                  for v in (0, 1, 2, 4)]
    return cells


def table_cells(motor: str) -> list[SenseCell]:
    """`typical`, and each of its senses alone (the others ideal) and all but it (it ideal)."""
    typical = named_senses("typical", motor)
    cells = [SenseCell("typical", "all", typical)]
    for section in SECTIONS:
        cells.append(SenseCell("alone", section, SenseSettings(**{section: getattr(typical, section)})))
        cells.append(SenseCell("all but", section, dataclasses.replace(typical, **{section: SECTIONS[section]()})))
    return cells


CELL_SETS = ("all", "table")  # every cell | ideal and the one-in / one-out table only (more episodes for the same time)


def sweep_cells(motor: str, which: str = "all") -> list[SenseCell]:
    """The cells `which` names (CELL_SETS)."""
    if which not in CELL_SETS:
        raise ValueError(f"cells: expected one of {', '.join(CELL_SETS)}, got {which!r}")
    if which == "table":
        return [SenseCell("ideal", "ideal", SenseSettings())] + table_cells(motor)
    return axis_cells(motor) + table_cells(motor)


def distinct_senses(cells: list[SenseCell]) -> list[SenseSettings]:
    """The cells' settings, each once, in order (the jobs to run)."""
    seen: dict[str, SenseSettings] = {}
    for cell in cells:
        seen.setdefault(senses_key(cell.senses.changes()), cell.senses)
    return list(seen.values())


def summarise(lines: list[dict], cells: list[SenseCell], motor: str) -> list[dict]:
    """One row per cell: episodes, SR and SPL of the first and the last trial, SR and SPL over every
    trial, collisions a trial (from `motor`'s lines of the cell's settings)."""
    by_key: dict[str, list[dict]] = {}
    for line in lines:
        if line.get("motor") == motor:
            by_key.setdefault(senses_key(line.get("senses") or {}), []).append(line)
    rows = []
    for cell in cells:
        mine = by_key.get(senses_key(cell.senses.changes()), [])
        last = max((line["trial"] for line in mine), default=0)
        first_trials = [line for line in mine if line["trial"] == 1]
        last_trials = [line for line in mine if line["trial"] == last]
        rows.append({
            "motor": motor, "axis": cell.axis, "value": cell.value, "senses": cell.senses.changes(),
            "episodes": len(first_trials), "trials": last,
            "sr_first": _mean(line["success"] for line in first_trials),
            "spl_first": _mean(line["spl"] for line in first_trials),
            "sr_last": _mean(line["success"] for line in last_trials),
            "spl_last": _mean(line["spl"] for line in last_trials),
            "sr": _mean(line["success"] for line in mine), "spl": _mean(line["spl"] for line in mine),
            "collisions": _mean(line["collisions"] for line in mine),
        })
    return rows


def _mean(values) -> float | None:
    values = [float(v) for v in values]
    return round(statistics.fmean(values), 4) if values else None
