"""Helpers for integration tests: the real controller process on a free loopback port."""

from __future__ import annotations

import time

from protocol.transport import ZenohSettings, free_tcp_endpoint
from simhost.body_link import BodyLink, LinkSettings
from simhost.launch import controller_process  # noqa: F401  (re-exported for the tests)


def body_link(endpoint: str, robot: str = "robot0", **overrides) -> BodyLink:
    settings = LinkSettings(robot=robot, zenoh=ZenohSettings(connect=(endpoint,)), wait_controller_s=30.0, **overrides)
    return BodyLink(settings)


def new_endpoint() -> str:
    return free_tcp_endpoint()


def wait_until(predicate, timeout: float = 5.0, interval: float = 0.02) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(interval)
    return predicate()
