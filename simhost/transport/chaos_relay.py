"""A chaos relay: a bad network between a body and a controller, for reliability tests and for
soaking a robot adapter at a desk.

    python -m simhost.transport.chaos_relay --listen EP_BODY --connect EP_CONTROLLER \\
        --body-robot A --controller-robot B --drop 0.05 --duplicate 0.05 --reorder 0.05 \\
        --delay 0.2 --seed 1 --stats relay.json

The body talks to `mbcx/<body-robot>`, the controller to `mbcx/<controller-robot>`; the relay
forwards frames (body → controller), commands (controller → body), control queries and their
replies, and each side's liveliness presence, with seeded faults on frames and commands:

| fault | what happens to one message |
|---|---|
| drop | never forwarded |
| duplicate | forwarded twice (each copy with its own delay) |
| delay | forwarded after an extra uniform delay in `delay_ms` |
| reorder | held back until the next message of the same key has gone (or `hold_ms` passed) |

Control queries are forwarded whole (a lost control call is an error the body reports, not a
fault this relay injects) after a small delay and, by default, only once every frame and
command still in flight has been delivered (`barrier_on_control`): protocol v1 cannot tell a
late frame or command of the previous trial from one of the new trial, since `seq` restarts at
`trial_start` (docs/reliability.md, "Known limits").

Counts per key (received, forwarded, dropped, duplicated, delayed, held, out_of_order: sent
with a seq below one already sent) are written as JSON to `--stats` at exit (SIGTERM/SIGINT) and
logged. Loopback only unless `--allow-remote`; scouting is off like every mbcx session.
"""

from __future__ import annotations

import argparse
import heapq
import json
import logging
import queue
import random
import signal
import sys
import threading
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import msgpack
import zenoh

from protocol.helpers.atomic_files import write_json
from protocol.helpers.cli_errors import OneLineParser, run_main
from protocol.keys import Keys
from protocol.transport import ZenohSettings, declare_alive, open_session


@dataclass(frozen=True)
class ChaosSettings:
    """Fault rates (probabilities per message, in [0, 1]) and timings of the relay."""

    drop: float = 0.0
    duplicate: float = 0.0
    delay: float = 0.0  # probability of an extra delay
    reorder: float = 0.0  # probability of holding a message back behind the next one
    delay_ms: tuple[float, float] = (1.0, 15.0)  # [ms] range of an extra delay
    hold_ms: float = 150.0  # [ms] a held message goes after this long if no other one came
    control_delay_ms: float = 2.0  # [ms] added to every control query
    control_timeout_s: float = 10.0  # [s] waiting for the controller's reply
    barrier_on_control: bool = True  # deliver frames/commands in flight before a control call
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("drop", "duplicate", "delay", "reorder"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"{name}: expected a probability in [0, 1], got {value}")
        lo, hi = self.delay_ms
        if not 0.0 <= lo <= hi:
            raise ValueError(f"delay_ms: expected 0 <= low <= high, got {self.delay_ms}")
        if self.hold_ms <= 0 or self.control_delay_ms < 0 or self.control_timeout_s <= 0:
            raise ValueError("hold_ms, control_timeout_s: expected > 0; control_delay_ms: expected >= 0")


@dataclass
class ChannelCounts:
    received: int = 0
    forwarded: int = 0  # copies sent
    dropped: int = 0
    duplicated: int = 0
    delayed: int = 0
    held: int = 0  # reorder: held back behind a later message
    out_of_order: int = 0  # sent with a seq below the highest one already sent


@dataclass
class RelayCounts:
    frame: ChannelCounts = field(default_factory=ChannelCounts)
    cmd: ChannelCounts = field(default_factory=ChannelCounts)
    control_queries: int = 0
    control_replies: int = 0
    control_errors: int = 0  # error replies and timeouts passed back to the body
    presence_events: int = 0


def _seq_of(payload: bytes) -> int | None:
    """The `seq` of a frame/command, read loosely (the relay forwards invalid bytes too)."""
    try:
        seq = msgpack.unpackb(payload, raw=False).get("seq")
    except Exception:  # noqa: BLE001 - not ours to judge
        return None
    return seq if isinstance(seq, int) else None


class ChaosRelay:
    """One Zenoh session: listens for the body, connects to the controller. `run(stop)` blocks."""

    def __init__(self, body_robot: str, controller_robot: str, zenoh_settings: ZenohSettings,
                 chaos: ChaosSettings = ChaosSettings(), log: logging.Logger | None = None) -> None:
        if body_robot == controller_robot:
            raise ValueError("body_robot and controller_robot: expected two namespaces, got one")
        self.body = Keys(body_robot)
        self.ctrl = Keys(controller_robot)
        self.zenoh_settings = zenoh_settings
        self.chaos = chaos
        self.log = log or logging.getLogger("chaos_relay")
        self.counts = RelayCounts()
        self._rng = random.Random(chaos.seed)
        self._events: queue.SimpleQueue = queue.SimpleQueue()
        self._pending: list[tuple[float, int, str, bytes]] = []  # heap: (due, order, channel, payload)
        self._held: dict[str, tuple[float, bytes] | None] = {"frame": None, "cmd": None}
        self._max_sent: dict[str, int] = {}
        self._order = 0
        self._idle = threading.Condition()  # notified when nothing is in flight
        self._quiet = True
        self._tokens: dict[str, zenoh.LivelinessToken] = {}

    # --- callbacks: enqueue only -------------------------------------------------------------

    def _on(self, channel: str):
        return lambda sample: self._events.put(("msg", channel, sample.payload.to_bytes()))

    def _on_presence(self, side: str):
        return lambda sample: self._events.put(("presence", side, sample.kind == zenoh.SampleKind.PUT))

    def _on_query(self, query: zenoh.Query) -> None:
        self.counts.control_queries += 1
        threading.Thread(target=self._forward_query, args=(query,), daemon=True).start()

    # --- the loop ----------------------------------------------------------------------------

    def run(self, stop: threading.Event) -> RelayCounts:
        with open_session(self.zenoh_settings) as session:
            self.session = session
            self._pubs = {
                "frame": session.declare_publisher(self.ctrl.frame, congestion_control=zenoh.CongestionControl.BLOCK),
                "cmd": session.declare_publisher(self.body.cmd, congestion_control=zenoh.CongestionControl.BLOCK),
            }
            subs = [
                session.declare_subscriber(self.body.frame, self._on("frame")),
                session.declare_subscriber(self.ctrl.cmd, self._on("cmd")),
                session.liveliness().declare_subscriber(self.body.alive_body, self._on_presence("body"), history=True),
                session.liveliness().declare_subscriber(self.ctrl.alive_controller, self._on_presence("controller"),
                                                        history=True),
            ]
            queryable = session.declare_queryable(self.body.control, self._on_query)
            self.log.info("relaying %s <-> %s with %s", self.body.namespace, self.ctrl.namespace, self.chaos)
            try:
                while not stop.is_set():
                    self._step()
            finally:
                queryable.undeclare()
                for sub in subs:
                    sub.undeclare()
                for token in self._tokens.values():
                    token.undeclare()
        self.log.info("stopped: %s", json.dumps(asdict(self.counts)))
        return self.counts

    def _next_due(self) -> float:
        dues = [d for d, *_ in self._pending[:1]] + [h[0] for h in self._held.values() if h is not None]
        return min(dues) if dues else time.monotonic() + 0.05

    def _step(self) -> None:
        timeout = max(0.0, min(self._next_due() - time.monotonic(), 0.05))
        try:
            event = self._events.get(timeout=timeout)
        except queue.Empty:
            event = None
        if event is not None:
            kind, what, value = event
            if kind == "msg":
                self._schedule(what, value)
            else:
                self._presence(what, value)
        now = time.monotonic()
        while self._pending and self._pending[0][0] <= now:
            _, _, channel, payload = heapq.heappop(self._pending)
            self._send(channel, payload)
        for channel, held in self._held.items():
            if held is not None and held[0] <= now:  # nothing overtook it in time: let it go
                self._held[channel] = None
                self._send(channel, held[1])
        quiet = not self._pending and all(h is None for h in self._held.values()) and self._events.empty()
        with self._idle:
            self._quiet = quiet
            if quiet:
                self._idle.notify_all()

    def _schedule(self, channel: str, payload: bytes) -> None:
        c, rng, counts = self.chaos, self._rng, getattr(self.counts, channel)
        counts.received += 1
        if rng.random() < c.drop:
            counts.dropped += 1
            return
        copies = 1
        if rng.random() < c.duplicate:
            counts.duplicated += 1
            copies = 2
        now = time.monotonic()
        for _ in range(copies):
            if self._held[channel] is None and rng.random() < c.reorder:
                counts.held += 1
                self._held[channel] = (now + c.hold_ms / 1000.0, payload)
                continue
            due = now
            if rng.random() < c.delay:
                counts.delayed += 1
                due += rng.uniform(*c.delay_ms) / 1000.0
            self._order += 1
            heapq.heappush(self._pending, (due, self._order, channel, payload))

    def _send(self, channel: str, payload: bytes) -> None:
        self._put(channel, payload)
        held = self._held[channel]
        if held is not None:  # the message held back goes right after this later one
            self._held[channel] = None
            self._put(channel, held[1])

    def _put(self, channel: str, payload: bytes) -> None:
        counts = getattr(self.counts, channel)
        seq = _seq_of(payload)
        if seq is not None:
            top = self._max_sent.get(channel)
            if top is not None and seq < top:
                counts.out_of_order += 1
            self._max_sent[channel] = seq if top is None else max(top, seq)
        self._pubs[channel].put(payload)
        counts.forwarded += 1

    def _presence(self, side: str, present: bool) -> None:
        """Mirror a side's liveliness token into the other namespace."""
        self.counts.presence_events += 1
        key = self.ctrl.alive_body if side == "body" else self.body.alive_controller
        if present and key not in self._tokens:
            self._tokens[key] = declare_alive(self.session, key)
        elif not present and key in self._tokens:
            self._tokens.pop(key).undeclare()
        self.log.info("%s %s: %s", side, "present" if present else "vanished", key)

    # --- control ------------------------------------------------------------------------------

    def _forward_query(self, query: zenoh.Query) -> None:
        c = self.chaos
        with query:  # finalised whatever happens
            payload = query.payload.to_bytes() if query.payload is not None else b""
            if c.barrier_on_control:
                with self._idle:
                    self._idle.wait_for(lambda: self._quiet, timeout=2 * c.hold_ms / 1000.0 + 0.5)
            time.sleep(c.control_delay_ms / 1000.0)
            self._max_sent.clear()  # a trial may restart seq: order is measured within a trial
            replied = False
            for reply in self.session.get(self.ctrl.control, payload=payload, timeout=c.control_timeout_s):
                if reply.ok is not None:
                    query.reply(self.body.control, reply.ok.payload.to_bytes())
                    self.counts.control_replies += 1
                else:
                    query.reply_err(reply.err.payload.to_bytes())
                    self.counts.control_errors += 1
                replied = True
                break
            if not replied:
                self.counts.control_errors += 1
                query.reply_err(f"chaos relay: no reply from {self.ctrl.control} within {c.control_timeout_s} s".encode())


def main(argv: list[str] | None = None) -> int:
    p = OneLineParser(prog="python -m simhost.transport.chaos_relay", description=__doc__,
                      formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--listen", required=True, help="endpoint the body connects to")
    p.add_argument("--connect", required=True, help="the controller's endpoint")
    p.add_argument("--body-robot", default="A")
    p.add_argument("--controller-robot", default="B")
    for name in ("drop", "duplicate", "delay", "reorder"):
        p.add_argument(f"--{name}", type=float, default=0.0, help="probability per frame/command")
    p.add_argument("--delay-ms", type=float, nargs=2, default=(1.0, 15.0), metavar=("LOW", "HIGH"))
    p.add_argument("--hold-ms", type=float, default=150.0)
    p.add_argument("--no-barrier", action="store_true", help="do not flush in-flight messages before control calls")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--stats", type=Path, default=None, help="write the counts here as JSON at exit")
    p.add_argument("--allow-remote", action="store_true")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, stream=sys.stderr, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    try:
        chaos = ChaosSettings(drop=args.drop, duplicate=args.duplicate, delay=args.delay, reorder=args.reorder,
                              delay_ms=tuple(args.delay_ms), hold_ms=args.hold_ms,
                              barrier_on_control=not args.no_barrier, seed=args.seed)
        relay = ChaosRelay(args.body_robot, args.controller_robot,
                           ZenohSettings(listen=(args.listen,), connect=(args.connect,), allow_remote=args.allow_remote),
                           chaos)
    except ValueError as exc:
        print(f"chaos_relay: bad setting: {exc}", file=sys.stderr)
        return 2
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    counts = relay.run(stop)
    if args.stats is not None:
        write_json(args.stats, asdict(counts))
    return 0


if __name__ == "__main__":
    sys.exit(run_main("simhost.transport.chaos_relay", main))
