"""What a simulated body declares it senses (`EpisodeStart.senses`, protocol/declared_senses.py),
from its sense settings: the same words a robot's adapter uses, so a run's records read alike."""

from __future__ import annotations

from protocol.declared_senses import DeclaredSenses
from simhost.senses.settings import SenseSettings


def declared_senses(senses: SenseSettings) -> DeclaredSenses:
    """The declaration of a body with `senses`: dead reckoning is odometry (with its heading
    source), the bumper layout and the camera's delay as set."""
    odometry = senses.odometry.pose != "truth"
    return DeclaredSenses(pose="odometry" if odometry else "truth",
                          heading=senses.odometry.heading if odometry else None,
                          bumpers=senses.bumpers.layout, camera_delay_frames=senses.camera.delay_frames)
