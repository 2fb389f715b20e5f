"""Angles as the protocol and the model use them: radians, counter-clockwise positive
(docs/protocol.md, "World frame"). One wrap for the controller, the protocol tools and the
simulator's episodes."""

from __future__ import annotations

import math


def wrap_angle(a: float) -> float:
    """An angle [rad] wrapped to (−π, π]."""
    r = math.remainder(a, math.tau)  # exact, in [−π, π]
    return math.pi if r == -math.pi else r
