"""A body's senses, whole: odometry, bumpers, camera and actuation, and the two named sets.

`ideal` is the body as it was before senses existed: the true pose, the exact push direction, a
noise-free frame at the instant it is rendered, exact (sliding) steps. `typical` gives each robot
the figures of the real robot it stands for; every value and its source is in docs/senses.md
("The parameter table"), which is where to look before changing one.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from simhost.senses.actuation import ActuationSettings
from simhost.senses.bumpers import BumperSettings
from simhost.senses.camera import CameraSenseSettings
from simhost.senses.odometry import OdometrySettings

SENSE_SETS = ("ideal", "typical")


@dataclass(frozen=True)
class SenseSettings:
    """What a body measures, and how its motors move (module doc). The defaults are `ideal`."""

    odometry: OdometrySettings = field(default_factory=OdometrySettings)
    bumpers: BumperSettings = field(default_factory=BumperSettings)
    camera: CameraSenseSettings = field(default_factory=CameraSenseSettings)
    actuation: ActuationSettings = field(default_factory=ActuationSettings)

    @property
    def is_ideal(self) -> bool:
        return self == SenseSettings()

    def check_motor(self, motor: str) -> None:
        """ValueError when a setting does not apply to `motor`'s robot (it would be ignored)."""
        self.actuation.check_motor(motor)

    def changes(self) -> dict[str, dict[str, Any]]:
        """The settings that differ from `ideal`, {section: {setting: value}} (JSON-ready; {} when
        ideal): what a trial line and run.json record, and what `senses_from_dict` reads back."""
        ideal = SenseSettings().to_dict()
        return {section: changed for section, values in self.to_dict().items()
                if (changed := {k: v for k, v in values.items() if ideal[section][k] != v})}

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """Plain data (JSON-ready) that `senses_from_dict` turns back into these settings."""
        return dataclasses.asdict(self)


SECTIONS: dict[str, type] = {f.name: f.default_factory for f in dataclasses.fields(SenseSettings)}  # type: ignore[misc]


def senses_from_dict(data: object, where: str = "senses") -> SenseSettings:
    """Settings from plain data: {section: {setting: value}}; a section or setting left out keeps
    its `ideal` value. ValueError naming the first unknown or bad entry."""
    if not isinstance(data, dict):
        raise ValueError(f"{where}: expected a map of sections {list(SECTIONS)}, got {type(data).__name__}")
    sections: dict[str, Any] = {}
    for name, values in data.items():
        if name not in SECTIONS:
            raise ValueError(f"{where}: unknown section {name!r}; expected one of {list(SECTIONS)}")
        if not isinstance(values, dict):
            raise ValueError(f"{where}.{name}: expected a map of settings, got {type(values).__name__}")
        known = [f.name for f in dataclasses.fields(SECTIONS[name])]
        for key in values:
            if key not in known:
                raise ValueError(f"{where}.{name}: unknown setting {key!r}; expected one of {known}")
        sections[name] = SECTIONS[name](**values)
    return SenseSettings(**sections)


# The `typical` set of each built-in robot: its row of docs/senses.md's parameter table. A kind
# registered without a row here has no `typical` set.
TYPICAL: dict[str, SenseSettings] = {
    "discrete": SenseSettings(  # Habitat's LoCoBot (a Kobuki base), as the Habitat Challenge 2020 ran it
        odometry=OdometrySettings(pose="dead_reckoning", heading="gyro", scale_sd=0.02, gyro_drift_deg_min=2.0),
        bumpers=BumperSettings(layout="kobuki"),
        camera=CameraSenseSettings(noise=0.1),
        actuation=ActuationSettings(locobot_multiplier=0.5, sliding=False),
    ),
    "velocity": SenseSettings(  # a TurtleBot 4 (an iRobot Create 3 base)
        odometry=OdometrySettings(pose="dead_reckoning", heading="gyro", scale_sd=0.10, gyro_drift_deg_min=2.0),
        bumpers=BumperSettings(layout="create3"),
        camera=CameraSenseSettings(delay_frames=2, noise=0.1),
        actuation=ActuationSettings(),
    ),
}


def _typical(motor: str) -> SenseSettings:
    try:
        return TYPICAL[motor]
    except KeyError:
        raise ValueError(f"motor: expected one of {list(TYPICAL)} (the robots with a typical set), got {motor!r}") from None


def named_senses(name: str, motor: str) -> SenseSettings:
    """The named set `name` ("ideal" | "typical") for `motor`'s robot."""
    if name == "ideal":
        return SenseSettings()
    if name == "typical":
        return _typical(motor)
    raise ValueError(f"senses: expected one of {SENSE_SETS} or a .json file, got {name!r}")
