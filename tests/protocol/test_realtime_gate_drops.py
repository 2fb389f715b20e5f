"""protocol.realtime_gate: a tick whose image the camera lost publishes no frame, and its bumper
event goes out with the next frame published."""

from __future__ import annotations

import numpy as np

from protocol.capture import Capture
from protocol.messages import Collision
from protocol.realtime_gate import GateSettings, RealtimeGate

IMAGE = np.zeros((4, 4, 3), np.uint8)
BUMP = Collision(hit=True, direction=1.25, force=0.0)


def capture(dropped: bool = False, collision: Collision = Collision(hit=False)) -> Capture:
    return Capture(image=IMAGE, x=0.0, y=0.0, heading=0.0, collision=collision, dropped=dropped)


def test_a_dropped_tick_publishes_nothing_and_its_bump_goes_with_the_next_frame() -> None:
    gate = RealtimeGate(GateSettings(), first_seq=10, t0=0.0)
    assert gate.frame(0, 0.0, capture()).seq == 10
    assert gate.frame(1, 1 / 30, capture(dropped=True, collision=BUMP)) is None
    assert gate.frame(2, 2 / 30, capture(dropped=True)) is None
    carried = gate.frame(3, 3 / 30, capture())
    assert carried.seq == 13 and carried.collision == BUMP  # the frame's own seq and time, the lost tick's bump
    assert not gate.frame(4, 4 / 30, capture()).collision.hit  # carried once
    assert (gate.result.frames, gate.result.dropped_frames) == (3, 2)


def test_a_frame_with_its_own_bump_keeps_it() -> None:
    gate = RealtimeGate(GateSettings(), first_seq=0, t0=0.0)
    gate.frame(0, 0.0, capture(dropped=True, collision=BUMP))
    own = Collision(hit=True, direction=-2.0, force=0.0)
    assert gate.frame(1, 1 / 30, capture(collision=own)).collision == own
