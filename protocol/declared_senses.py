"""What a body says it senses: sent with `episode_start` (`EpisodeStart.senses`, docs/protocol.md §3).

A frame carries a pose and a collision whatever the body is; this says where they come from, so
that a run's records (and `protocol.body_check`) can tell a simulator handing over the truth from
a robot reading its wheels and bump switches. The controller runs the same model either way: the
declaration describes, it does not configure. Every field may be left unknown (None, or absent on
the wire), and a body that declares nothing sends no `senses` at all (docs/protocol.md §3).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from protocol.bumpers import BUMPER_LAYOUTS

POSE_SOURCES = ("truth", "odometry")  # the simulator's true pose | the robot's own estimate (it drifts)
HEADING_SOURCES = ("wheels", "gyro")  # where the odometry's heading comes from
MAX_DELAY_FRAMES = 300  # [frames] 10 s at 30 Hz: a camera later than this is a fault, not a delay


class SensesError(ValueError):
    """A declaration that makes no sense; `field` names the bad entry (e.g. "bumpers")."""

    def __init__(self, field: str, problem: str) -> None:
        self.field = field
        self.problem = problem
        super().__init__(f"senses.{field}: {problem}")


@dataclass(frozen=True)
class DeclaredSenses:
    """A body's senses as it declares them (module doc); None = not said."""

    pose: str | None = None  # POSE_SOURCES: what `frame.x`, `y`, `heading` are
    heading: str | None = None  # HEADING_SOURCES, with pose "odometry": what turns the odometry's heading
    bumpers: str | None = None  # a layout of protocol.bumpers: "continuous" (the exact push) | "kobuki" | "create3"
    camera_delay_frames: int | None = None  # [frames] 0..MAX_DELAY_FRAMES: frame n carries the image taken at n − k

    def __post_init__(self) -> None:
        for name, options in (("pose", POSE_SOURCES), ("heading", HEADING_SOURCES), ("bumpers", tuple(BUMPER_LAYOUTS))):
            value = getattr(self, name)
            if value is not None and (not isinstance(value, str) or value not in options):
                raise SensesError(name, f"expected one of {', '.join(options)} (or none: unknown), got {value!r}")
        if self.heading is not None and self.pose != "odometry":
            raise SensesError("heading", f"a heading source is said only with pose 'odometry', got pose {self.pose!r}")
        k = self.camera_delay_frames
        if k is not None and (isinstance(k, bool) or not isinstance(k, int) or not 0 <= k <= MAX_DELAY_FRAMES):
            raise SensesError("camera_delay_frames", f"expected an integer 0..{MAX_DELAY_FRAMES}, got {k!r}")

    def as_map(self) -> dict[str, Any]:
        """The wire form: the fields that are known (an unknown one is left out)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if getattr(self, f.name) is not None}

    @classmethod
    def from_map(cls, values: Any) -> "DeclaredSenses":
        """From the wire form (None entries read as unknown); SensesError naming the first bad entry."""
        if not isinstance(values, dict):
            raise SensesError("<map>", f"expected a map, got {type(values).__name__}")
        known = [f.name for f in dataclasses.fields(cls)]
        for key in values:
            if key not in known:
                shown = key if isinstance(key, str) and len(key) <= 64 and key.isprintable() else repr(key)[:64]
                raise SensesError(shown, f"unknown entry; expected one of {', '.join(known)}")
        return cls(**{k: v for k, v in values.items() if v is not None})

    def describe(self) -> str:
        """One line for a report, unknown entries named as such."""
        pose = "pose unknown" if self.pose is None else f"pose {self.pose}"
        if self.heading is not None:
            pose += f" (heading from {self.heading})"
        if self.bumpers is None:
            bumpers = "bumpers unknown"
        elif BUMPER_LAYOUTS[self.bumpers].continuous:
            bumpers = f"bumpers {self.bumpers} (the exact push direction)"
        else:
            bumpers = f"bumpers {self.bumpers} ({len(BUMPER_LAYOUTS[self.bumpers].zones)} zones, their centres)"
        delay = ("camera delay unknown" if self.camera_delay_frames is None
                 else f"camera delay {self.camera_delay_frames} frame(s)")
        return f"{pose}, {bumpers}, {delay}"
