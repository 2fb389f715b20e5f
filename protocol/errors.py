"""The one error family of the wire."""

from __future__ import annotations


class ProtocolError(ValueError):
    """A message that does not follow protocol v1. `field` names the offending field
    (dotted for nested ones, e.g. "collision.direction"; "<payload>" for undecodable bytes)."""

    def __init__(self, field: str, problem: str) -> None:
        self.field = field
        self.problem = problem
        super().__init__(f"{field}: {problem}")
