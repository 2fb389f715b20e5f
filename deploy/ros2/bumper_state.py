"""Which bumper zones are pressed, from a robot's bumper messages, for one frame at a time.

Robots tell it in three ways: a Kobuki sends one `BumperEvent` each time a zone is pressed or
released (`change`); a Create 3 sends the whole set pressed now, periodically (`replace`); a push
vector is one bump with no release (`tap`). A frame reports every zone pressed at its capture or
pressed at any time since the last frame (`take`), so a bump shorter than a frame period is not
lost, and a zone held down is reported on every frame, as the simulator's bumpers do
(docs/senses.md, "Bumpers"). Plain data, no locks: the caller holds its own.
"""

from __future__ import annotations


class PressedSignals:
    """The robot's zone signals (a message constant or a frame id) pressed now and since `take`."""

    def __init__(self) -> None:
        self._now: set[int | str] = set()
        self._since: set[int | str] = set()

    def change(self, signal: int | str, pressed: bool) -> None:
        if pressed:
            self._now.add(signal)
            self._since.add(signal)
        else:
            self._now.discard(signal)

    def replace(self, signals: frozenset[int | str]) -> None:
        self._now = set(signals)
        self._since |= signals

    def tap(self, signal: int | str) -> None:
        self._since.add(signal)

    def take(self) -> frozenset[int | str]:
        """The zones pressed now or since the last take; starts a new frame's collection."""
        taken = frozenset(self._now | self._since)
        self._since = set()
        return taken
