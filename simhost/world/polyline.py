"""The length of a polyline: a geodesic's (`simhost.world.geodesic`) and a trial's path (the p of
SPL, `simhost.task.metrics`)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def path_length(points: np.ndarray | Sequence[Sequence[float]]) -> float:
    """[m] length of a polyline, points shape (N, 2) or (N, 3); 0 for fewer than 2 points."""
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] not in (2, 3):
        raise ValueError(f"points: expected shape (N, 2) or (N, 3), got {p.shape}")
    if len(p) < 2:
        return 0.0
    return float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))
