"""A minimal Foxglove WebSocket client (subprotocol `foxglove.sdk.v1`): reads the advertised
channels, subscribes to all of them and keeps what arrives per topic. The live view's test and its
benchmark use it as the viewer; as a command it counts what a viewer would receive:

    python -m simhost.viz.ws_client ws://127.0.0.1:8765 --seconds 30
"""

from __future__ import annotations

import argparse
import json
import signal
import struct
import sys
import threading
import time

from websockets.sync.client import connect

from protocol.helpers.cli_errors import OneLineParser, run_main

SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA = 0x01  # binary opcode: u8 op, u32 subscription id, u64 log time [ns], payload


class FoxgloveClient:
    """`client = FoxgloveClient(url, seconds).start()`; `client.join()` stops it."""

    def __init__(self, url: str, seconds: float, keep: bool = True) -> None:
        """Listen to `url` for at most `seconds` (or until `join`); `keep=False` only counts."""
        self.url = url
        self.seconds = seconds
        self.keep = keep
        self.channels: dict[int, dict] = {}  # id -> the advertised channel (topic, encoding, schemaName, schema)
        self.messages: dict[str, list[bytes]] = {}
        self.counts: dict[str, int] = {}
        self.server_info: dict | None = None
        self.error: BaseException | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="foxglove-client", daemon=True)

    def start(self) -> "FoxgloveClient":
        self._thread.start()
        return self

    def join(self) -> None:
        """Stop listening now and wait for the thread."""
        self._stop.set()
        self._thread.join(timeout=self.seconds + 10)

    def _run(self) -> None:
        deadline = time.monotonic() + self.seconds
        try:
            with connect(self.url, subprotocols=[SUBPROTOCOL], open_timeout=10) as ws:
                while time.monotonic() < deadline and not self._stop.is_set():
                    try:
                        data = ws.recv(timeout=0.2)
                    except TimeoutError:
                        continue
                    if isinstance(data, str):
                        self._text(ws, json.loads(data))
                    elif data[0] == MESSAGE_DATA:
                        (sub,) = struct.unpack_from("<I", data, 1)
                        topic = self.channels[sub]["topic"]
                        self.counts[topic] = self.counts.get(topic, 0) + 1
                        if self.keep:
                            self.messages.setdefault(topic, []).append(bytes(data[13:]))
        except Exception as exc:  # the server went away: what came so far stands
            self.error = exc

    def _text(self, ws, message: dict) -> None:
        if message["op"] == "serverInfo":
            self.server_info = message
        elif message["op"] == "advertise":
            new = [c for c in message["channels"] if c["id"] not in self.channels]
            for c in new:
                self.channels[c["id"]] = c
            ws.send(json.dumps({"op": "subscribe",
                                "subscriptions": [{"id": c["id"], "channelId": c["id"]} for c in new]}))


def main(argv: list[str] | None = None) -> int:
    p = OneLineParser(prog="python -m simhost.viz.ws_client", description=__doc__,
                      formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("url")
    p.add_argument("--seconds", type=float, default=30.0)
    args = p.parse_args(argv)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    client = FoxgloveClient(args.url, args.seconds, keep=False).start()
    stop.wait(args.seconds)
    client.join()
    print(json.dumps({"counts": client.counts, "error": repr(client.error) if client.error else None}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(run_main("simhost.viz.ws_client", main))
