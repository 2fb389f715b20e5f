"""Counting dropped messages: every malformed or out-of-order input is counted by kind and
logged once per kind, so a flood of bad input can neither crash the loop nor flood the log."""

from __future__ import annotations

import logging
from collections import Counter
from dataclasses import dataclass, field


@dataclass
class RejectCounter:
    """Counts rejected inputs by (source, kind), logging the first of each kind."""

    log: logging.Logger
    counts: Counter = field(default_factory=Counter)

    def reject(self, source: str, kind: str, detail: str) -> None:
        key = (source, kind)
        if key not in self.counts:
            self.log.warning("dropped %s message (%s): %s; further ones are only counted", source, kind, detail)
        self.counts[key] += 1

    @property
    def total(self) -> int:
        return sum(self.counts.values())

    def as_dict(self) -> dict[str, int]:
        return {f"{source}:{kind}": n for (source, kind), n in sorted(self.counts.items())}
