"""Counting dropped messages: every malformed or out-of-order input is counted by kind and
logged once per kind, so a flood of bad input can neither crash the loop nor flood the log."""

from __future__ import annotations

import logging
from collections import Counter
from dataclasses import dataclass, field


MAX_KINDS = 64  # distinct kinds per source; beyond, a hostile sender's new kinds count as OTHER
OTHER = "<other>"


@dataclass
class RejectCounter:
    """Counts rejected inputs by (source, kind), logging the first of each kind. At most
    MAX_KINDS kinds per source are told apart (a flood of made-up field names can neither grow
    the counter nor the log without bound); further kinds are counted under OTHER."""

    log: logging.Logger
    counts: Counter = field(default_factory=Counter)

    def reject(self, source: str, kind: str, detail: str) -> None:
        key = (source, kind)
        if key not in self.counts:
            if sum(1 for s, _ in self.counts if s == source) >= MAX_KINDS:
                key = (source, OTHER)
                if key not in self.counts:
                    self.log.warning("dropped %s message (%s): %s; %d kinds seen, new kinds are counted as %s",
                                     source, kind, detail, MAX_KINDS, OTHER)
            else:
                self.log.warning("dropped %s message (%s): %s; further ones are only counted", source, kind, detail)
        self.counts[key] += 1

    @property
    def total(self) -> int:
        return sum(self.counts.values())

    def as_dict(self) -> dict[str, int]:
        return {f"{source}:{kind}": n for (source, kind), n in sorted(self.counts.items())}
