"""Zenoh session set-up and liveliness: the only module of `protocol` that imports Zenoh.

Defaults are embedded and loopback-only: peer mode, multicast scouting off, gossip off, endpoints
on 127.0.0.1 (or unix sockets). A deployment that must reach a LAN passes `allow_remote=True` or
loads one of the configs in `deploy/` (ZENOH_NOTES.md: unknown keys raise, null-default keys are
inserted whole).
"""

from __future__ import annotations

import ipaddress
import json
import os
import re
import socket
import threading
import time
from dataclasses import dataclass, field

import zenoh

from protocol.helpers.cli_errors import UsageError

LOOPBACK_HOSTS = ("localhost",)


@dataclass(frozen=True)
class ZenohSettings:
    """How one process joins the Zenoh network."""

    mode: str = "peer"  # "peer" | "client"
    listen: tuple[str, ...] = ()  # endpoints, e.g. "tcp/127.0.0.1:7447", "unixsock-stream//tmp/x.sock"
    connect: tuple[str, ...] = ()
    lease_ms: int = 1000  # [ms] how soon a hung (not killed) peer is declared gone
    shared_memory: bool = True  # zero-copy between processes on one machine
    allow_remote: bool = False  # accept non-loopback endpoints (deployments only)
    config_file: str | None = None  # a json5 Zenoh config; the fields above then only add endpoints

    def __post_init__(self) -> None:
        if self.mode not in ("peer", "client"):
            raise ValueError(f"mode: expected 'peer' or 'client', got {self.mode!r}")
        if self.lease_ms < 100:
            raise ValueError(f"lease_ms: expected >= 100, got {self.lease_ms}")
        for endpoint in (*self.listen, *self.connect):
            check_endpoint(endpoint, self.allow_remote)


def check_endpoint(endpoint: str, allow_remote: bool = False) -> None:
    """Raise UsageError (a ValueError) unless `endpoint` is a Zenoh locator on loopback (or a unix socket)."""
    proto, sep, address = endpoint.partition("/")
    if not sep or not address:
        raise UsageError(f"endpoint: expected '<proto>/<address>', got {endpoint!r}")
    if proto == "unixsock-stream":
        return
    if proto not in ("tcp", "udp", "tls", "quic"):
        raise UsageError(f"endpoint: unsupported protocol {proto!r} in {endpoint!r}")
    host, _, port = address.rpartition(":")
    host = host.strip("[]")
    if not port.isdigit():
        raise UsageError(f"endpoint: expected host:port, got {endpoint!r}")
    if allow_remote:
        return
    if host in LOOPBACK_HOSTS:
        return
    try:
        if ipaddress.ip_address(host).is_loopback:
            return
    except ValueError:
        pass
    raise UsageError(
        f"endpoint: {endpoint!r} is not on loopback; pass --allow-remote (allow_remote=True in code;"
        " deployments only) to use it"
    )


def free_tcp_endpoint() -> str:
    """A loopback TCP endpoint on a port that was free a moment ago (tests never use fixed ports)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return f"tcp/127.0.0.1:{s.getsockname()[1]}"


def make_config(settings: ZenohSettings) -> zenoh.Config:
    """A Zenoh config with scouting and gossip off and only the given endpoints."""
    config = read_config_file(settings.config_file) if settings.config_file else zenoh.Config()
    if not settings.config_file:
        config.insert_json5("mode", json.dumps(settings.mode))
        config.insert_json5("scouting/multicast/enabled", "false")
        config.insert_json5("scouting/gossip/enabled", "false")
        config.insert_json5("transport/link/tx/lease", str(settings.lease_ms))
        config.insert_json5("transport/shared_memory/enabled", json.dumps(settings.shared_memory))
        # Without explicit endpoints a peer would listen on every interface: pin it to loopback.
        config.insert_json5("listen/endpoints", json.dumps(list(settings.listen)))
    elif settings.listen:
        config.insert_json5("listen/endpoints", json.dumps(list(settings.listen)))
    if settings.connect:
        config.insert_json5("connect/endpoints", json.dumps(list(settings.connect)))
    if settings.config_file:
        check_file_config(config, settings.config_file, settings.allow_remote)
    return config


def read_config_file(path: str) -> zenoh.Config:
    """A Zenoh config file as zenoh reads it; a `UsageError` naming the file and zenoh's complaint."""
    if not os.path.isfile(path):
        raise UsageError(f"{path}: no such Zenoh config file: check the path")
    try:
        return zenoh.Config.from_file(path)
    except zenoh.ZError as exc:  # zenoh's message ends with the Rust source line: not the user's concern
        why = re.sub(r"\s+at \S+\.rs:\d+\.?", "", " ".join(str(exc).split())) or type(exc).__name__
        raise UsageError(f"{path}: not a Zenoh config zenoh can read ({why})") from None


def check_file_config(config: zenoh.Config, source: str, allow_remote: bool = False) -> None:
    """Refuse a config file that would talk to the network unless `allow_remote` (deployments).

    Zenoh's defaults for keys a file leaves out are network-facing (multicast scouting and gossip
    on, a peer listening on every interface), so without `allow_remote` a file must switch both
    scouting kinds off explicitly and keep every endpoint on loopback. A UsageError names the key.
    """
    if allow_remote:
        return
    for key in ("scouting/multicast/enabled", "scouting/gossip/enabled"):
        if json.loads(config.get_json(key)) is not False:
            raise UsageError(
                f"{source}: {key}: expected false (Zenoh's default is on); set it, or pass allow_remote"
                " (--allow-remote) for a deployment that must scout the network"
            )
    mode = json.loads(config.get_json("mode")) or "peer"
    for key in ("listen/endpoints", "connect/endpoints"):
        endpoints = json.loads(config.get_json(key)) or []
        if isinstance(endpoints, dict):  # per-mode form: {"router": [...], "peer": [...]}
            endpoints = endpoints.get(mode) or []
        for endpoint in endpoints:
            try:
                check_endpoint(endpoint)
            except ValueError as exc:
                raise UsageError(f"{source}: {key}: {exc}") from None


class AddressError(UsageError):
    """A session could not open: an endpoint busy, nothing listening at the one to connect to, or
    refused; the message names the endpoint and what to do."""


def open_session(settings: ZenohSettings) -> zenoh.Session:
    """Open a session; the caller closes it (`with open_session(...) as s:`). AddressError when
    Zenoh refuses (a busy listen endpoint, no peer at a client's connect endpoint)."""
    config = make_config(settings)
    try:
        return zenoh.open(config)
    except zenoh.ZError as exc:
        raise AddressError(address_problem(settings, str(exc))) from exc


def address_problem(settings: ZenohSettings, error: str) -> str:
    """One line for Zenoh's refusal to open a session: which endpoint, and what to do."""
    if "Address already in use" in error:
        busy = [e for e in settings.listen if e.rsplit(":", 1)[-1] in error] or list(settings.listen)
        return (f"cannot listen on {', '.join(busy)}: the address is in use (another controller, router or"
                " body is there): stop it, or choose another endpoint (e.g. --listen tcp/127.0.0.1:7450)")
    if "Unable to connect" in error:
        return (f"nothing listens at {', '.join(settings.connect)}: start that process first (a controller,"
                " or a router: python -m simhost.transport.router --listen ENDPOINT), or check the endpoint")
    return (f"Zenoh could not open a session (listen {list(settings.listen)}, connect {list(settings.connect)}):"
            f" {error.split(' at /')[0]}")


@dataclass
class PeerPresence:
    """Tracks one liveliness token (the peer process's presence), fed by a Zenoh callback.

    The callback only flips flags under a lock (ZENOH_NOTES.md: never block in callbacks); the
    owning loop reads them.
    """

    key: str
    present: bool = False
    appeared: int = 0  # times the peer appeared
    vanished: int = 0  # times the peer vanished
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)
    _changed: threading.Condition = field(init=False, repr=False)
    _subscriber: object | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        self._changed = threading.Condition(self._lock)

    def attach(self, session: zenoh.Session) -> "PeerPresence":
        self._subscriber = session.liveliness().declare_subscriber(self.key, self._on_sample, history=True)
        return self

    def _on_sample(self, sample: zenoh.Sample) -> None:
        with self._changed:
            if sample.kind == zenoh.SampleKind.PUT:
                if not self.present:
                    self.appeared += 1
                self.present = True
            else:
                if self.present:
                    self.vanished += 1
                self.present = False
            self._changed.notify_all()

    def wait(self, present: bool = True, timeout: float | None = None) -> bool:
        """Block until the peer is (or is not) present; False on timeout."""
        deadline = None if timeout is None else time.monotonic() + timeout
        with self._changed:
            while self.present != present:
                remaining = None if deadline is None else deadline - time.monotonic()
                if remaining is not None and remaining <= 0:
                    return False
                self._changed.wait(remaining if remaining is None else min(remaining, 0.5))
            return True

    def snapshot(self) -> tuple[bool, int, int]:
        with self._lock:
            return self.present, self.appeared, self.vanished

    def close(self) -> None:
        if self._subscriber is not None:
            self._subscriber.undeclare()  # type: ignore[attr-defined]
            self._subscriber = None


def declare_alive(session: zenoh.Session, key: str) -> zenoh.LivelinessToken:
    """Announce this process on `key` until the token is undeclared or the process dies."""
    return session.liveliness().declare_token(key)
