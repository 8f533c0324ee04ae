"""The websocket's gatekeeping and robustness against the real engine (real sati-core, real
pybullet, the small ``far_reach`` scene): Origin / Host / token checks, the handshake, malformed
messages, and several viewers with one in control (two real Chromium tabs)."""

from __future__ import annotations

import json
import math
import socket
from collections.abc import Iterator

import pytest
from websockets.exceptions import ConnectionClosed, InvalidStatus
from websockets.sync.client import connect

from gui.gui_support import (
    MALFORMED,
    by_name,
    click_object,
    gui_server,
    hello,
    open_page,
    origin_of,
    record_states,
    screenshot,
    truth,
    wait_objects,
    wait_went_through,
    ws_url,
)
from sati.gui import GuiServer

SCENE = "far_reach"
TIMEOUT_S = 10.0
#: Headless actions take 1-5 s of wall time; this is the bound on a stuck one.
ACTION_TIMEOUT_MS = 60_000


@pytest.fixture(scope="module")
def token_server(session) -> Iterator[GuiServer]:
    """Loopback, but with a token, as a non-loopback bind would have."""
    with gui_server(session, token="s3cret-token") as dut:
        yield dut


@pytest.fixture()
def engine_events(session) -> Iterator[list]:
    """Every event the engine emits during the test."""
    events: list = []
    unsubscribe = session.subscribe(events.append)
    yield events
    unsubscribe()


def _actions_started(events: list) -> list:
    return [e for e in events if e.kind == "action_started"]


def _open(url: str, origin: str | None):
    return connect(ws_url(url), origin=origin, open_timeout=TIMEOUT_S, close_timeout=2)


def _greeting(ws) -> dict:
    ws.send(hello())
    while True:
        raw = ws.recv(timeout=TIMEOUT_S)
        if isinstance(raw, str):
            msg = json.loads(raw)
            if msg["type"] == "welcome":
                return msg


def _drain_until(ws, kind: str) -> dict:
    while True:
        raw = ws.recv(timeout=TIMEOUT_S)
        if isinstance(raw, str) and json.loads(raw)["type"] == kind:
            return json.loads(raw)


def test_same_origin_is_accepted_and_greeted(server: GuiServer, session) -> None:
    with _open(server.url, origin_of(server.url)) as ws:
        welcome = _greeting(ws)
        assert welcome["protocol"] == 1 and welcome["state"] == "ready"
        assert {(o["id"], o["name"]) for o in welcome["objects"]} == {(o.id, o.name) for o in session.objects()}
        _drain_until(ws, "scene_ready")


@pytest.mark.parametrize("origin", [None, "http://evil.example", "null", "http://127.0.0.1:1"])
def test_foreign_or_missing_origin_is_refused(server: GuiServer, origin: str | None) -> None:
    with pytest.raises(InvalidStatus) as e, _open(server.url, origin):
        pass
    assert e.value.response.status_code == 403


def _raw_handshake(port: int, headers: list[str]) -> str:
    """Sends a websocket upgrade request by hand; returns the status line."""
    with socket.create_connection(("127.0.0.1", port), timeout=TIMEOUT_S) as sock:
        lines = ["GET /ws HTTP/1.1", "Upgrade: websocket", "Connection: Upgrade",
                 "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==", "Sec-WebSocket-Version: 13", *headers]
        sock.sendall(("\r\n".join(lines) + "\r\n\r\n").encode())
        return sock.recv(4096).decode("latin-1").splitlines()[0]


def test_foreign_or_repeated_host_header_is_refused(server: GuiServer) -> None:
    """A page on another name that resolves here (DNS rebinding) must not get in."""
    port = server.policy.port
    ok = [f"Host: 127.0.0.1:{port}", f"Origin: http://127.0.0.1:{port}"]
    assert " 101 " in _raw_handshake(port, ok)
    rebound = ["Host: rebound.example:7000", "Origin: http://rebound.example:7000"]
    assert " 403 " in _raw_handshake(port, rebound)
    assert " 403 " in _raw_handshake(port, [*ok, "Host: rebound.example:7000"])
    assert " 403 " in _raw_handshake(port, [*ok, "Origin: http://evil.example"])


def test_token_is_required_when_set(token_server: GuiServer) -> None:
    assert token_server.url.endswith("?token=s3cret-token")
    bare = token_server.url.split("?")[0]
    for url in (bare, bare + "?token=wrong"):
        with pytest.raises(InvalidStatus) as e, _open(url, origin_of(bare)):
            pass
        assert e.value.response.status_code == 403
    with _open(token_server.url, origin_of(bare)) as ws:
        assert _greeting(ws)["type"] == "welcome"


def test_wrong_protocol_version_is_refused_with_a_reason(server: GuiServer) -> None:
    with _open(server.url, origin_of(server.url)) as ws:
        ws.send(json.dumps({"type": "hello", "protocol": 99}))
        msg = json.loads(ws.recv(timeout=TIMEOUT_S))
        assert msg["type"] == "refused" and "protocol 1" in msg["reason"]
        with pytest.raises(ConnectionClosed):
            ws.recv(timeout=TIMEOUT_S)


def test_malformed_messages_are_ignored_and_the_server_still_serves(server: GuiServer, session,
                                                                   engine_events: list) -> None:
    warnings_before = server.warnings
    before = truth(session)
    near = by_name(session, "red cube")
    with _open(server.url, origin_of(server.url)) as ws:
        _greeting(ws)
        _drain_until(ws, "scene_ready")
        for raw in MALFORMED:
            try:
                ws.send(raw)
            except ConnectionClosed:
                break  # an oversized frame closes this socket (1009); the server goes on
        # a connection that sent only bad messages (but no oversize frame) still answers
    with _open(server.url, origin_of(server.url)) as ws:
        _greeting(ws)
        for raw in [m for m in MALFORMED if not (isinstance(m, str) and len(m) > 4000)]:
            ws.send(raw)
        ws.send(json.dumps({"type": "ping", "t": 1.5}))
        assert _drain_until(ws, "pong")["t"] == 1.5
        ws.send(json.dumps({"type": "menu", "object_id": near.id, "request_id": 3}))
        menu = _drain_until(ws, "menu")
        assert menu["request_id"] == 3 and [(i["action"], i["ok"]) for i in menu["items"]] == [("pick", True), ("push", True)]
    assert server.warnings - warnings_before >= len(MALFORMED) - 3
    # none of them reached the engine as an action, and nothing moved
    assert _actions_started(engine_events) == [] and session.state.value == "ready"
    assert all(math.dist(p, truth(session)[n][0]) < 1e-3 for n, (p, _) in before.items())


@pytest.mark.browser
def test_a_page_without_its_token_says_so_and_offers_nothing(browser, token_server: GuiServer) -> None:
    context = browser.new_context()
    page = context.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    try:
        page.goto(token_server.url.split("?")[0])
        page.wait_for_selector("body[data-refused=token]", timeout=30_000)
        status = page.get_by_test_id("scene-status").inner_text()
        assert "access token" in status and "?token=" in status, status
        for button in ("perceive-button", "reset-button", "undo-button", "stop-button"):
            assert page.get_by_test_id(button).is_disabled(), button
        assert errors == []
    finally:
        context.close()


def test_ping_takes_any_page_age(server: GuiServer) -> None:
    with _open(server.url, origin_of(server.url)) as ws:
        _greeting(ws)
        for t in (0.0, 999_999.0, 1_000_001.5, 3.6e9):  # up to 1000 hours open
            ws.send(json.dumps({"type": "ping", "t": t}))
            assert _drain_until(ws, "pong")["t"] == t


def test_no_hello_means_no_scene(server: GuiServer) -> None:
    with _open(server.url, origin_of(server.url)) as ws:
        ws.send(json.dumps({"type": "perceive"}))
        with pytest.raises((ConnectionClosed, TimeoutError)):
            while True:  # nothing but the close arrives
                raw = ws.recv(timeout=TIMEOUT_S)
                assert not isinstance(raw, bytes), "scene data sent before the hello"


@pytest.mark.browser
def test_two_tabs_one_in_control(browser, server: GuiServer, session, engine_events: list) -> None:
    near = by_name(session, "red cube")
    first = open_page(browser, server.url)
    second = open_page(browser, server.url)
    try:
        wait_objects(first, session)
        first.wait_for_selector("[data-testid=control-badge][data-control=yes]")
        second.wait_for_selector("[data-testid=control-badge][data-control=no]")
        assert second.get_by_test_id("take-control").is_visible()
        # the watcher sees the menu, greyed out
        click_object(second, near.id)
        second.get_by_test_id("action-menu").wait_for(state="visible")
        assert "disabled" in (second.get_by_test_id("menu-pick").get_attribute("class") or "")
        second.keyboard.press("Escape")
        # a watcher's action is refused by the server even if the page is bypassed
        second.evaluate("(id) => window.sati.send({type: 'action', action: 'pick', args: {id}})", near.id)
        second.get_by_test_id("error-window").wait_for(state="visible")
        assert "control" in second.get_by_test_id("error-message").inner_text()
        second.get_by_test_id("error-close").click()
        assert _actions_started(engine_events) == [] and session.state.value == "ready"
        assert "another tab has control" in second.get_by_test_id("hint").inner_text()
        # take control: both tabs are told, in plain words; act, and the other tab sees it all
        second.get_by_test_id("take-control").click()
        second.wait_for_selector("[data-testid=control-badge][data-control=yes]")
        first.wait_for_selector("[data-testid=control-badge][data-control=no]")
        first.get_by_test_id("notice").wait_for(state="visible")
        assert "Another tab took control" in first.get_by_test_id("notice").inner_text()
        assert "You took control" in second.get_by_test_id("notice").inner_text()
        assert "another tab has control" in first.get_by_test_id("control-badge").inner_text()
        assert "Watching" in first.get_by_test_id("hint").inner_text()
        for tab in (first, second):
            assert "viewer" not in tab.get_by_test_id("control-badge").inner_text()
        assert first.get_by_test_id("undo-button").is_disabled() and first.get_by_test_id("reset-button").is_disabled()
        record_states(first)
        click_object(second, near.id)
        second.get_by_test_id("menu-pick").click()
        # the headless pick is over in about a second: the watcher's badge history shows it ran
        wait_went_through(first, ["ready", "executing", "tooled"], ACTION_TIMEOUT_MS)
        assert first.get_by_test_id("held-badge").inner_text() == "holding red cube"
        assert session.held is not None and session.held.id == near.id
        first.wait_for_function("(id) => !window.sati.objects().some((o) => o.id === id)", arg=near.id)
        screenshot(first, "07b-watcher-sees-the-pick")
        assert first.get_by_test_id("subaction-popup").is_hidden()  # only the operator gets it
        second.get_by_test_id("subaction-popup").wait_for(state="visible")
        # and back: the first tab takes control while holding, and gets the pop-up
        first.get_by_test_id("take-control").click()
        first.get_by_test_id("subaction-popup").wait_for(state="visible")
        second.wait_for_selector("[data-testid=subaction-popup]", state="hidden")
        assert "Another tab took control" in second.get_by_test_id("notice").inner_text()
        assert first.errors == [] and second.errors == []
    finally:
        first.context.close()
        second.context.close()
        session.reset_scene()
