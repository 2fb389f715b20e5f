"""The body's side of the protocol: frames out, commands in, control calls, presence.

Robot-agnostic: the pybullet robots, the kinematic robot and a real robot's adapter all use it.
Zenoh callbacks only decode and store the newest command under a lock; the caller's loop waits.
"""

from __future__ import annotations

import logging
import threading
import time
from dataclasses import dataclass, field
from typing import Callable

import zenoh

from protocol.codec import decode, encode
from protocol.errors import ProtocolError
from protocol.keys import Keys
from protocol.rejects import RejectCounter
from protocol.messages import Ack, Command, EpisodeStart, Frame, TrialEnd, TrialStart
from protocol.transport import PeerPresence, ZenohSettings, declare_alive, open_session


class BodyError(RuntimeError):
    """The controller did not answer as the protocol requires; the message says who and what."""


class ControllerVanished(BodyError):
    """The controller's liveliness token disappeared (it died or was stopped)."""


class LockstepTimeout(BodyError):
    """No command for a frame after all resends."""


@dataclass(frozen=True)
class LinkSettings:
    """Timing of the body's side of the link."""

    robot: str = "robot0"
    zenoh: ZenohSettings = field(default_factory=lambda: ZenohSettings(connect=("tcp/127.0.0.1:7447",)))
    command_timeout_s: float = 0.5  # [s] lockstep: resend the frame after this long without its command
    resends: int = 10  # lockstep: resends of one frame before giving up
    control_timeout_s: float = 10.0  # [s] a control call (consolidation may save a file)
    wait_controller_s: float = 60.0  # [s] how long to wait for the controller to appear
    wait_report_s: float = 5.0  # [s] how often to say what it waits for


@dataclass
class LinkStats:
    frames_sent: int = 0
    frames_resent: int = 0
    commands_received: int = 0
    commands_stale: int = 0  # seq older than what was already received
    commands_rejected: int = 0  # malformed, dropped


class BodyLink:
    """`with BodyLink(settings) as link:` opens the session and declares the body's token."""

    def __init__(self, settings: LinkSettings, log: logging.Logger | None = None) -> None:
        self.settings = settings
        self.keys = Keys(settings.robot)
        self.log = log or logging.getLogger(f"body[{settings.robot}]")
        self.stats = LinkStats()
        self._cond = threading.Condition()
        self._latest: Command | None = None
        self._latest_at = 0.0  # [s] monotonic arrival time of `_latest`
        self.rejects = RejectCounter(self.log)
        # Taps see every payload sent or received: (key, payload, "out" | "in", perf_counter_ns at the
        # event), for recording (protocol.recording) and profiling; they must not block.
        self.taps: list[Callable[[str, bytes, str, int], None]] = []

    def __enter__(self) -> "BodyLink":
        self._session = open_session(self.settings.zenoh)
        self._frame_pub = self._session.declare_publisher(self.keys.frame, express=True)
        self._cmd_sub = self._session.declare_subscriber(self.keys.cmd, self._on_command)
        self._token = declare_alive(self._session, self.keys.alive_body)
        self.controller = PeerPresence(self.keys.alive_controller).attach(self._session)
        return self

    @property
    def session(self) -> zenoh.Session:
        """The open session (e.g. to subscribe to telemetry while profiling or recording)."""
        return self._session

    def _tap(self, key: str, payload: bytes, direction: str, t_ns: int) -> None:
        for tap in self.taps:
            tap(key, payload, direction, t_ns)

    def __exit__(self, *exc: object) -> None:
        self.controller.close()
        self._token.undeclare()
        self._cmd_sub.undeclare()
        self._session.close()

    # --- commands ------------------------------------------------------------------------------

    def _on_command(self, sample: zenoh.Sample) -> None:
        arrived_ns = time.perf_counter_ns()
        raw = sample.payload.to_bytes()
        if self.taps:
            self._tap(self.keys.cmd, raw, "in", arrived_ns)
        try:
            command = decode(raw, Command)
        except ProtocolError as exc:
            with self._cond:
                self.stats.commands_rejected += 1
                self.rejects.reject("command", exc.field, str(exc))
            return
        with self._cond:
            self.stats.commands_received += 1
            if self._latest is not None and command.seq < self._latest.seq:
                self.stats.commands_stale += 1
                return
            self._latest, self._latest_at = command, time.monotonic()
            self._cond.notify_all()

    def reset_commands(self) -> None:
        """Forget received commands (a new trial restarts frame seq)."""
        with self._cond:
            self._latest = None

    def latest_command(self, newer_than: int) -> tuple[Command | None, float]:
        """Real time: the newest command whose seq is > `newer_than`, and its age [s]."""
        with self._cond:
            if self._latest is None or self._latest.seq <= newer_than:
                return None, float("inf")
            return self._latest, time.monotonic() - self._latest_at

    # --- frames --------------------------------------------------------------------------------

    def publish(self, frame: Frame) -> bytes:
        payload = encode(frame)
        if self.taps:
            self._tap(self.keys.frame, payload, "out", time.perf_counter_ns())
        self._frame_pub.put(payload)
        self.stats.frames_sent += 1
        return payload

    def exchange(self, frame: Frame) -> Command:
        """Lockstep: publish `frame`, wait for the command answering it, resending the frame when
        it is late. Raises ControllerVanished or LockstepTimeout naming the robot and the frame."""
        payload = self.publish(frame)
        s = self.settings
        for attempt in range(s.resends + 1):
            deadline = time.monotonic() + s.command_timeout_s
            with self._cond:
                while True:
                    if self._latest is not None and self._latest.seq == frame.seq:
                        return self._latest
                    remaining = deadline - time.monotonic()
                    if remaining <= 0:
                        break
                    self._cond.wait(min(remaining, 0.05))
                    if not self.controller.present:
                        raise ControllerVanished(
                            f"robot {s.robot}: the controller vanished while frame {frame.seq} waited for its command"
                        )
            if attempt < s.resends:
                if self.taps:
                    self._tap(self.keys.frame, payload, "out", time.perf_counter_ns())
                self._frame_pub.put(payload)
                self.stats.frames_resent += 1
        raise LockstepTimeout(
            f"robot {s.robot}: no command for frame {frame.seq} after {s.resends} resends"
            f" ({(s.resends + 1) * s.command_timeout_s:.1f} s)"
        )

    # --- control and presence ------------------------------------------------------------------

    def wait_for_controller(self) -> None:
        """Block until the controller's token is seen; BodyError after `wait_controller_s`."""
        s = self.settings
        give_up = time.monotonic() + s.wait_controller_s
        while not self.controller.wait(True, timeout=min(s.wait_report_s, max(0.0, give_up - time.monotonic()))):
            if time.monotonic() >= give_up:
                raise BodyError(
                    f"robot {s.robot}: no controller appeared on {self.keys.alive_controller} within"
                    f" {s.wait_controller_s:.0f} s (connect {list(s.zenoh.connect)}, listen {list(s.zenoh.listen)})"
                )
            self.log.info("waiting for the controller: no liveliness token on %s yet (connect %s, listen %s)",
                          self.keys.alive_controller, list(s.zenoh.connect), list(s.zenoh.listen))

    def control(self, request: EpisodeStart | TrialStart | TrialEnd) -> Ack:
        """Send a control query; the Ack, or BodyError saying what went wrong."""
        payload = encode(request)
        if self.taps:
            self._tap(self.keys.control, payload, "out", time.perf_counter_ns())
        replies = self._session.get(
            self.keys.control, payload=payload, timeout=self.settings.control_timeout_s
        )
        for reply in replies:
            if reply.ok is None:
                raise BodyError(f"robot {self.settings.robot}: control call refused: {reply.err.payload.to_bytes()!r}")
            answer = reply.ok.payload.to_bytes()
            if self.taps:
                self._tap(self.keys.control, answer, "in", time.perf_counter_ns())
            ack = decode(answer, Ack)
            if not ack.ok:
                raise BodyError(f"robot {self.settings.robot}: {ack.request} refused: {ack.error}")
            return ack
        raise BodyError(
            f"robot {self.settings.robot}: no reply to {type(request).__name__} on {self.keys.control}"
            f" within {self.settings.control_timeout_s:.0f} s"
        )
