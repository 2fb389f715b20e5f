"""What a body measures at one tick, and the frame that carries it (docs/protocol.md §3 `frame`).

Every body returns a `Capture`: the simulator's robots (`simhost.world`) and a robot's adapter
(`deploy/`); `frame_of` is the one conversion to the wire, in lockstep and in real time alike.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from protocol.messages import Collision, Frame


@dataclass(frozen=True)
class Capture:
    """What a body measures at one tick (after a step, or at reset)."""

    image: np.ndarray  # uint8 (h, w, 3) RGB or (h, w) mono
    x: float  # [m] odometry, world frame
    y: float  # [m]
    heading: float  # [rad] CCW from +x
    collision: Collision = field(default_factory=lambda: Collision(hit=False))  # of the step that led here
    # the camera lost this tick's image: in real time no frame goes out (the gate carries its
    # collision to the next one); in lockstep the frame goes out with the last image sent
    dropped: bool = False


def frame_of(seq: int, t: float, applied_seq: int, capture: Capture) -> Frame:
    """The wire frame for one capture (heading wrapped to [-π, π])."""
    image = np.ascontiguousarray(capture.image, dtype=np.uint8)
    return Frame(
        seq=seq, t=t, applied_seq=applied_seq, image=image.tobytes(), w=int(image.shape[1]), h=int(image.shape[0]),
        encoding="rgb8" if image.ndim == 3 else "mono8", x=float(capture.x), y=float(capture.y),
        heading=float(math.remainder(capture.heading, math.tau)), collision=capture.collision,
    )
