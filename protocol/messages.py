"""Protocol v1 messages as plain data (no Zenoh, no msgpack here).

One frozen dataclass per message. Every field says its unit, frame and range; `codec.py` holds
each field to exactly these when decoding. The written spec is `docs/protocol.md`.

World frame: the body's fixed odometry frame for the episode; x, y in metres; angles in radians,
counter-clockwise positive, wrapped to [-π, π].
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from protocol.declared_senses import DeclaredSenses
from protocol.motors import CommandMode

PROTOCOL_VERSION = 1

Encoding = Literal["rgb8", "mono8"]
MotorMode = CommandMode  # Command.mode (protocol/motors.py); EpisodeStart.motor names a registered kind
DiscreteAction = Literal["forward", "left", "right", "stop"]
Outcome = Literal["success", "timeout", "aborted"]
ControlRequest = Literal["episode_start", "trial_start", "trial_end"]

CHANNELS: dict[str, int] = {"rgb8": 3, "mono8": 1}
SUCCESS_RADIUS = 0.2  # [m] the default success radius of an episode (the paper's and Habitat's)
CONTROL_HZ = 30.0  # [Hz] frames a second: the paper's control and render rate, on either side of the wire
FRAME_SIDE = 256  # [px] the default camera side: the frames of the authors' released code
MAX_IMAGE_SIDE = 1024  # [px] per side; 1024x1024 RGB = 3 MiB, the largest frame accepted


@dataclass(frozen=True)
class Collision:
    """The collision event of one frame."""

    hit: bool  # a collision happened during the step that led to this frame
    direction: float = 0.0  # [rad] [@frame world] push received, pointing away from the obstacle; 0 when no hit
    force: float = 0.0  # [N] >= 0, magnitude of the push; 0 when not measured (e.g. kinematic robot)


@dataclass(frozen=True)
class Frame:
    """body -> controller on `<ns>/frame`: one camera image with the odometry taken with it."""

    seq: int  # [0, 2^63) +1 per frame published; increasing within a trial
    t: float  # [s] body clock, >= 0, non-decreasing
    applied_seq: int  # [-1, 2^63) seq of the command whose effect this frame shows; -1 = none yet
    image: bytes  # row-major, top row first, len == w*h*channels(encoding)
    w: int  # [px] [1, 1024]
    h: int  # [px] [1, 1024]
    encoding: Encoding  # rgb8: 3 bytes R,G,B per pixel; mono8: 1 byte
    x: float  # [m] [@frame world] robot centre
    y: float  # [m] [@frame world]
    heading: float  # [rad] [@frame world] [-π, π], CCW from +x
    collision: Collision = field(default_factory=lambda: Collision(hit=False))


@dataclass(frozen=True)
class Command:
    """controller -> body on `<ns>/cmd`: the answer to frame `seq`."""

    seq: int  # the seq of the frame this command answers
    mode: MotorMode  # the command mode of the episode's motor kind (protocol/motors.py): "discrete" | "velocity"
    linear: float = 0.0  # [-1, 1] normalised forward speed (velocity mode; 0 in discrete mode)
    angular: float = 0.0  # [-1, 1] normalised turn rate, + = CCW (velocity mode; 0 in discrete)
    action: DiscreteAction | None = None  # discrete mode: required; velocity mode: None or "stop"
    compute_us: int = 0  # [µs] >= 0 controller time from frame received to command sent


@dataclass(frozen=True)
class EpisodeStart:
    """body -> controller query on `<ns>/control`: a new episode; the controller resets all memory."""

    episode_id: str  # 1..256 characters
    goal: tuple[float, float]  # [m] [@frame world] goal position (x, y)
    success_radius: float  # [m] (0, 100]; the controller says stop within it
    max_frames: int  # [1, 10^7] frames per trial before the body times out
    motor: str  # a registered motor kind (protocol/motors.py), e.g. "discrete" | "velocity"
    agent: dict | None = None  # controller settings (variant, parameters); validated by the controller
    resume: bool = False  # keep the memory the controller holds (e.g. reloaded after a restart)
    # what the body senses (protocol/declared_senses.py); None = not declared (optional on the wire, left
    # out when None)
    senses: DeclaredSenses | None = None


@dataclass(frozen=True)
class TrialStart:
    """body -> controller query: trial `trial` of the episode starts; frame seq may restart."""

    episode_id: str
    trial: int  # [1, 10^6]


@dataclass(frozen=True)
class TrialEnd:
    """body -> controller query: the trial ended; the controller consolidates memory."""

    episode_id: str
    trial: int  # [1, 10^6]
    outcome: Outcome
    frames: int  # [0, 10^7] frames stepped in the trial
    path_length: float  # [m] >= 0 distance travelled by the robot centre
    collisions: int  # [0, 10^7] collision events in the trial
    spl: float | None = None  # [0, 1] when the body knows the geodesic length; else None
    reason: str = ""  # why it ended (e.g. "controller vanished"), <= 1024 characters


@dataclass(frozen=True)
class Consolidation:
    """What the controller did with its memory at the end of a trial."""

    consolidated: bool  # intermediate-term memory went into long-term memory
    ltm_changed: bool  # long-term memory differs from before the trial
    learning_finished: bool  # LTM did not change after this trial (docs/model.md §5 "End of learning")
    views_learned_left: int  # >= 0 depressed KC->MBON_L synapse sets (views) in the current weights
    views_learned_right: int  # >= 0 likewise for MBON_R
    memory_checksum: str  # sha256 hex of the weights and the memory ledger after consolidation


@dataclass(frozen=True)
class Ack:
    """controller -> body reply to a control query."""

    request: ControlRequest  # what was answered
    ok: bool  # False: the request was refused; `error` says why
    episode_id: str
    trial: int = 0  # [0, 10^6] 0 for episode_start
    error: str = ""  # <= 1024 characters
    consolidation: Consolidation | None = None  # set in the reply to trial_end
    # set in the reply to episode_start (optional on the wire): what the controller runs, as a flat
    # settings map — "variant", "profile", and every rule set to another value than the profile's
    agent: dict | None = None


@dataclass(frozen=True)
class Telemetry:
    """controller -> anyone on `<ns>/telemetry`: per-step figures, for profiling."""

    seq: int  # seq of the frame answered
    step_us: int  # [µs] >= 0 model step time (frame decoded -> command ready)
    z_left: float  # [0, 1] left MBON
    z_right: float  # [0, 1] right MBON
    phi: float  # [rad] [-π, π] MB modulation
    mode: str  # "goal" | "escape" | "stop" | "idle"
    frames_replaced: int  # >= 0 real time: frames overwritten before being answered (total)
    overruns: int  # >= 0 real time: loop periods that took longer than the period (total)
    rejected: int  # >= 0 malformed messages dropped (total)
    trial: int = 0  # [0, 10^6] the trial this frame belongs to; 0 = unknown (optional on the wire)
    dan_left: bool = False  # the left DAN's depression was applied this frame (optional on the wire)
    dan_right: bool = False  # likewise the right DAN (optional on the wire)
    profile: str = ""  # <= 32 characters: the model profile running ("published" | "paper"); "" = unknown


ControlMessage = EpisodeStart | TrialStart | TrialEnd
Message = Frame | Command | EpisodeStart | TrialStart | TrialEnd | Ack | Telemetry

MESSAGE_TYPES: dict[type, str] = {
    Frame: "frame",
    Command: "command",
    EpisodeStart: "episode_start",
    TrialStart: "trial_start",
    TrialEnd: "trial_end",
    Ack: "ack",
    Telemetry: "telemetry",
}
