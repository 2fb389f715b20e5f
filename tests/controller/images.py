"""Seeded synthetic camera frames with structure (rectangles on a background)."""

from __future__ import annotations

import numpy as np


def structured_image(rng: np.random.Generator, h: int = 64, w: int = 64) -> np.ndarray:
    """An RGB uint8 frame: a random background with 2-7 random coloured rectangles."""
    img = np.empty((h, w, 3), np.uint8)
    img[...] = rng.integers(0, 256, 3)
    for _ in range(int(rng.integers(2, 8))):
        y0 = int(rng.integers(0, h - 2))
        x0 = int(rng.integers(0, w - 2))
        rh = int(rng.integers(max(2, h // 16), max(3, h // 2)))
        rw = int(rng.integers(max(2, w // 16), max(3, w // 2)))
        img[y0:y0 + rh, x0:x0 + rw] = rng.integers(0, 256, 3)
    return img
