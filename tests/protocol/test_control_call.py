"""A body's control call (`RobotLink.control`) over real Zenoh sessions on loopback: a controller
whose liveliness token is seen before its control queryable has reached the body is asked again
(nothing was delivered), while an answer that is an error is never resent."""

from __future__ import annotations

import contextlib
import threading
import time

import pytest

from protocol.codec import decode, encode
from protocol.keys import Keys
from protocol.messages import Ack, EpisodeStart
from protocol.robot_link import LinkError, RobotLink, RobotLinkSettings
from protocol.transport import ZenohSettings, declare_alive, open_session
from tests.processes import new_endpoint

START = EpisodeStart(episode_id="ep", goal=(1.0, 2.0), success_radius=0.2, max_frames=10, motor="velocity")


def _controller(endpoint: str, queryable_after_s: float, answer: str, received: list, stop: threading.Event,
                linked: threading.Event) -> None:
    """A stand-in controller: its token at once, its control queryable `queryable_after_s` after the
    body has seen the token (however long a loaded machine takes to get there)."""
    keys = Keys("robot0")
    with open_session(ZenohSettings(listen=(endpoint,))) as session:
        token = declare_alive(session, keys.alive_controller)
        linked.wait(30.0)
        stop.wait(queryable_after_s)

        def on_query(query) -> None:
            received.append(decode(query.payload.to_bytes(), EpisodeStart))
            if answer == "ack":
                query.reply(keys.control, encode(Ack(request="episode_start", ok=True, episode_id="ep")))
            else:
                query.reply_err(b"controller failed")

        queryable = session.declare_queryable(keys.control, on_query)
        stop.wait(30.0)
        queryable.undeclare()
        token.undeclare()


@contextlib.contextmanager
def _linked(queryable_after_s: float, answer: str, control_timeout_s: float = 5.0):
    """A body's link to a stand-in controller, once its token is seen; (link, what it received)."""
    endpoint, received, stop, linked = new_endpoint(), [], threading.Event(), threading.Event()
    thread = threading.Thread(target=_controller, args=(endpoint, queryable_after_s, answer, received, stop, linked))
    thread.start()
    try:
        settings = RobotLinkSettings(zenoh=ZenohSettings(connect=(endpoint,)), wait_controller_s=20.0,
                                     control_timeout_s=control_timeout_s)
        with RobotLink(settings) as link:
            link.wait_for_controller()
            linked.set()
            yield link, received
    finally:
        linked.set()
        stop.set()
        thread.join(timeout=30.0)


def _call(queryable_after_s: float, answer: str) -> tuple[object, list, int]:
    with _linked(queryable_after_s, answer) as (link, received):
        try:
            result: object = link.control(START)
        except LinkError as e:
            result = e
        return result, received, link.stats.control_retries


def test_a_control_call_before_the_queryable_arrives_is_asked_again_and_answered_once():
    ack, received, retries = _call(queryable_after_s=0.5, answer="ack")
    assert isinstance(ack, Ack) and ack.ok
    assert retries >= 1  # the token came first: the first queries matched nothing
    assert received == [START]  # delivered once


def test_an_error_answer_is_not_resent():
    error, received, _ = _call(queryable_after_s=0.0, answer="error")
    assert isinstance(error, LinkError) and "controller failed" in str(error)
    assert received == [START]


@pytest.mark.timeout(60)
def test_no_queryable_at_all_gives_up_after_the_control_timeout():
    with _linked(queryable_after_s=60.0, answer="ack", control_timeout_s=1.0) as (link, _):
        started = time.monotonic()
        with pytest.raises(LinkError, match="no reply to EpisodeStart"):
            link.control(START)
        assert 0.9 <= time.monotonic() - started < 5.0
        assert link.stats.control_retries >= 5
