"""Bumper layouts: which binary zone a contact presses, and the push direction a zone stands for.

A robot's bumper has a few switches, each covering an arc of the body's front; it tells that a
zone is pressed, not where on it nor how hard. The simulator host turns a contact into the zone it
presses (`simhost.senses.bumpers`) and a robot's adapter (`deploy/`) turns its robot's bumper
messages into the same zones, so both send the controller the same thing: the zone's centre as a
push direction (docs/protocol.md §3 `frame`, `collision`).

Angles here are body-frame bearings of the contact, in degrees, counter-clockwise from straight
ahead (left positive), in (−180, 180]. The layouts and their sources are in docs/senses.md:

- `kobuki`: 3 zones of 60°, left (30°, 90°], centre [−30°, 30°], right [−90°, −30°)
  (the Kobuki's Gazebo plugin; `signal`: `kobuki_msgs/BumperEvent.bumper`, LEFT 0, CENTER 1, RIGHT 2)
- `create3`: 5 sectors of 36° over [−90°, 90°), each closed at its right end
  (the Create 3 simulator; `signal`: the `HazardDetection` frame_id)
- `continuous`: no zones: the exact direction (the simulator's contact), as before senses existed
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from protocol.angles import wrap_angle


@dataclass(frozen=True)
class BumperZone:
    """One switch: the arc of contact bearings that presses it."""

    name: str  # ours: "left", "centre", "right", "front_left", ...
    signal: int | str  # the robot's own identifier for it (a message constant or a frame id)
    low_deg: float  # [deg] body frame, the arc's clockwise end
    high_deg: float  # [deg] its counter-clockwise end
    low_closed: bool = True  # the bound itself presses this zone
    high_closed: bool = True

    def __post_init__(self) -> None:
        if not (-180.0 <= self.low_deg < self.high_deg <= 180.0):
            raise ValueError(f"bumper zone {self.name!r}: expected −180 ≤ low < high ≤ 180 [deg],"
                             f" got {self.low_deg}, {self.high_deg}")

    @property
    def centre_deg(self) -> float:
        return (self.low_deg + self.high_deg) / 2

    @property
    def centre(self) -> float:
        """[rad] the bearing the zone reports (it cannot tell more)."""
        return math.radians(self.centre_deg)

    def contains(self, bearing_deg: float) -> bool:
        above = bearing_deg >= self.low_deg if self.low_closed else bearing_deg > self.low_deg
        below = bearing_deg <= self.high_deg if self.high_closed else bearing_deg < self.high_deg
        return above and below


@dataclass(frozen=True)
class BumperLayout:
    """A robot's bumper: its zones (none: `continuous`, the exact direction)."""

    name: str
    zones: tuple[BumperZone, ...] = ()

    def __post_init__(self) -> None:
        for a, b in zip(self.zones, self.zones[1:]):
            if a.high_deg > b.low_deg or (a.high_deg == b.low_deg and a.high_closed and b.low_closed):
                raise ValueError(f"bumper layout {self.name!r}: zones {a.name!r} and {b.name!r} overlap")

    @property
    def continuous(self) -> bool:
        return not self.zones

    def zone_of(self, bearing: float) -> BumperZone | None:
        """The zone a contact at body-frame `bearing` [rad] presses; None outside every zone (a
        contact behind the bumper presses nothing). Only for layouts with zones."""
        if self.continuous:
            raise ValueError(f"bumper layout {self.name!r}: has no zones (it reports the exact direction)")
        degrees = math.degrees(wrap_angle(bearing))
        return next((zone for zone in self.zones if zone.contains(degrees)), None)

    def zone_named(self, signal: int | str) -> BumperZone:
        """The zone a robot's message names (`signal`), for an adapter; ValueError naming the known ones."""
        for zone in self.zones:
            if zone.signal == signal:
                return zone
        raise ValueError(f"bumper layout {self.name!r}: no zone {signal!r}; expected one of"
                         f" {[z.signal for z in self.zones]}")


BUMPER_LAYOUTS: dict[str, BumperLayout] = {
    "continuous": BumperLayout("continuous"),
    "kobuki": BumperLayout("kobuki", (
        BumperZone("right", 2, -90.0, -30.0, low_closed=True, high_closed=False),
        BumperZone("centre", 1, -30.0, 30.0),
        BumperZone("left", 0, 30.0, 90.0, low_closed=False, high_closed=True),
    )),
    "create3": BumperLayout("create3", tuple(
        BumperZone(name, f"bump_{name}", -90.0 + 36.0 * i, -54.0 + 36.0 * i, low_closed=True, high_closed=False)
        for i, name in enumerate(("right", "front_right", "front_center", "front_left", "left"))
    )),
}


def bumper_layout(name: str) -> BumperLayout:
    """The layout called `name` (ValueError naming the known ones)."""
    try:
        return BUMPER_LAYOUTS[name]
    except KeyError:
        raise ValueError(f"bumper layout: expected one of {list(BUMPER_LAYOUTS)}, got {name!r}") from None


def contact_bearing(push_direction: float, heading: float) -> float:
    """[rad] body-frame bearing of the obstacle from a push direction (world frame, pointing away
    from the obstacle, docs/protocol.md §3) and the robot's heading."""
    return wrap_angle(push_direction - math.pi - heading)


def push_direction(bearing: float, heading: float) -> float:
    """[rad] the world-frame push direction (pointing away from the obstacle) of a contact at
    body-frame `bearing`, turned into the world frame with `heading` (docs/protocol.md §3)."""
    return wrap_angle(heading + bearing + math.pi)


def zones_bearing(zones: Sequence[BumperZone]) -> float:
    """[rad] the bearing several pressed zones stand for together: the circular mean of their
    centres (left and right together: straight ahead)."""
    if not zones:
        raise ValueError("zones_bearing: expected at least one pressed zone, got none")
    return math.atan2(sum(math.sin(z.centre) for z in zones), sum(math.cos(z.centre) for z in zones))


def pressed_zones(layout: BumperLayout, signals: Iterable[int | str]) -> tuple[BumperZone, ...]:
    """The zones of `layout` a robot's message names as pressed (`signal`s: a message constant or
    a frame id), in the layout's order; ValueError naming a signal the layout has no zone for."""
    named = {layout.zone_named(signal).name for signal in signals}
    return tuple(zone for zone in layout.zones if zone.name in named)


def pressed_push(zones: Sequence[BumperZone], heading: float) -> float:
    """[rad] the world-frame push direction that pressed `zones` report: their centre(s)
    (`zones_bearing`) turned into the world frame with the robot's `heading` (docs/protocol.md §3)."""
    return push_direction(zones_bearing(zones), heading)
