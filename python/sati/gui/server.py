"""The GUI's web server: the page, its static files and the websocket, on one port.

``GET /`` serves the page, ``/static/...`` its scripts (meshcat's viewer bundle comes from the
``meshcat`` package), ``/ws`` is the websocket. On the websocket, binary frames from the server
are meshcat commands (msgpack, as meshcat's own server sends them) and text frames are UI
messages (JSON; see ``docs/gui.md``). Several browsers may watch; one holds control.
"""

from __future__ import annotations

import asyncio
import itertools
import json
import logging
import mimetypes
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import meshcat
from websockets.asyncio.server import Server, ServerConnection, serve
from websockets.datastructures import Headers
from websockets.exceptions import ConnectionClosed
from websockets.http11 import Request, Response

from sati.gui.messages import (
    CONTROL_TYPES,
    MAX_MESSAGE_BYTES,
    PROTOCOL_VERSION,
    MessageError,
    parse,
)
from sati.gui.security import AccessPolicy
from sati.gui.session_bridge import BridgeParams, SessionBridge

log = logging.getLogger("sati.gui")

STATIC_DIR = Path(__file__).resolve().parent / "static"
MESHCAT_BUNDLE = Path(meshcat.__file__).resolve().parent / "viewer" / "dist" / "main.min.js"


@dataclass(frozen=True)
class GuiParams:
    """Where and how the GUI serves.

    Attributes:
        host: address to listen on; anything but loopback requires the access token.
        port: TCP port (0 picks a free one).
        token: access token; None makes one when ``host`` is not loopback.
        hello_timeout_s: a websocket that does not say hello within this is closed.
        send_queue: messages queued per browser; a browser that falls further behind loses
            joint-state updates (they are superseded anyway) and then its connection.
        ping_interval_s: websocket keep-alive ping period (s); ping_timeout_s: its timeout.
        bridge: settings of the session bridge.
    """

    host: str = "127.0.0.1"
    port: int = 7000
    token: str | None = None
    hello_timeout_s: float = 10.0
    send_queue: int = 512
    ping_interval_s: float = 20.0
    ping_timeout_s: float = 20.0
    bridge: BridgeParams = field(default_factory=BridgeParams)


class _Client:
    def __init__(self, cid: int, ws: ServerConnection, size: int) -> None:
        self.id = cid
        self.ws = ws
        self.queue: asyncio.Queue = asyncio.Queue(size)
        self.ready = False

    def send(self, message: dict | bytes | str, *, droppable: bool = False) -> bool:
        """Queues a message; False when the browser is hopelessly behind."""
        if isinstance(message, dict):
            message = json.dumps(message, separators=(",", ":"), allow_nan=False)
        if droppable and self.queue.qsize() >= self.queue.maxsize // 2:
            return True  # superseded by the next one; keep room for what must arrive
        try:
            self.queue.put_nowait(message)
            return True
        except asyncio.QueueFull:
            return droppable


class GuiServer:
    """Serves the GUI for one Session (duck-typed; see ``docs/gui.md``)."""

    def __init__(self, session: Any, params: GuiParams = GuiParams()) -> None:
        self.session = session
        self.params = params
        self.policy = AccessPolicy.for_bind(params.host, params.port, params.token)
        self.bridge = SessionBridge(session, self, params.bridge)
        self._clients: dict[int, _Client] = {}
        self._ids = itertools.count(1)
        self.controller: int | None = None
        self._server: Server | None = None
        self._thread: threading.Thread | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._stopped: asyncio.Event | None = None
        self.warnings = 0  #: browser messages refused so far (for tests and logs)
        self._started = threading.Event()
        self._error: BaseException | None = None

    # ----------------------------------------------------------------- running
    @property
    def url(self) -> str:
        """The URL to open (with the token when one is required)."""
        return self.policy.url()

    async def serve(self) -> None:
        """Serves until :meth:`shutdown` (on this loop) or cancellation."""
        self._loop = asyncio.get_running_loop()
        self._stopped = asyncio.Event()
        await self.bridge.start()
        async with serve(
            self._handler, self.params.host, self.params.port, process_request=self._process_request,
            max_size=MAX_MESSAGE_BYTES, ping_interval=self.params.ping_interval_s,
            ping_timeout=self.params.ping_timeout_s, close_timeout=2.0,
        ) as server:
            self._server = server
            port = server.sockets[0].getsockname()[1]
            self.policy = AccessPolicy(self.params.host, port, self.policy.token)
            self._started.set()
            await self._stopped.wait()
        await self.bridge.stop()

    def start_in_thread(self, timeout: float = 60.0) -> GuiServer:
        """Runs :meth:`serve` on a private loop in a daemon thread; returns once listening.

        Raises:
            RuntimeError: the server did not start within ``timeout`` seconds.
        """
        def main() -> None:
            try:
                asyncio.run(self.serve())
            except BaseException as e:  # noqa: BLE001 - reported to the starting thread
                self._error = e
                self._started.set()

        self._thread = threading.Thread(target=main, name="sati-gui", daemon=True)
        self._thread.start()
        if not self._started.wait(timeout) or self._error is not None:
            raise RuntimeError(f"the GUI server did not start: {self._error}")
        return self

    def shutdown(self, timeout: float = 10.0) -> None:
        """Stops serving (from any thread) and waits for the server thread."""
        if self._loop is not None and self._stopped is not None and not self._loop.is_closed():
            self._loop.call_soon_threadsafe(self._stopped.set)
        if self._thread is not None:
            self._thread.join(timeout)

    # ----------------------------------------------------------------- HTTP
    def _process_request(self, connection: ServerConnection, request: Request) -> Response | None:
        path = request.path.split("?", 1)[0]
        if path == "/ws":
            origin, host = request.headers.get_all("Origin"), request.headers.get_all("Host")
            reason = "repeated Origin or Host header" if len(origin) > 1 or len(host) > 1 else \
                self.policy.check(request.path, origin[0] if origin else None, host[0] if host else None)
            if reason is not None:
                log.warning("refused a websocket from %s: %s", connection.remote_address, reason)
                return connection.respond(403, f"refused: {reason}\n")
            return None
        if path == "/access":
            # Lets the page say why its websocket is refused (never reveals the token).
            body = json.dumps({"token_required": self.policy.token is not None,
                               "token_ok": self.policy.token_ok(request.path)})
            return _bytes_response(body.encode(), "application/json")
        if path in ("/", "/index.html"):
            return _file_response(STATIC_DIR / "index.html")
        if path == "/static/meshcat.min.js":
            return _file_response(MESHCAT_BUNDLE)
        if path.startswith("/static/"):
            target = (STATIC_DIR / path.removeprefix("/static/")).resolve()
            if STATIC_DIR in target.parents and target.is_file():
                return _file_response(target)
        return connection.respond(404, "not found\n")

    # ----------------------------------------------------------------- websocket
    async def _handler(self, ws: ServerConnection) -> None:
        client = _Client(next(self._ids), ws, self.params.send_queue)
        writer = asyncio.create_task(self._writer(client))
        try:
            if not await self._hello(client):
                return
            self._clients[client.id] = client
            if self.controller is None:
                self.controller = client.id
            self._greet(client)
            self._broadcast_control()
            async for raw in ws:
                await self._on_message(client, raw)
        except ConnectionClosed:
            pass
        finally:
            self._clients.pop(client.id, None)
            if self.controller == client.id:
                self.controller = next(iter(self._clients), None)
                self._broadcast_control()
            writer.cancel()

    async def _hello(self, client: _Client) -> bool:
        try:
            raw = await asyncio.wait_for(client.ws.recv(), self.params.hello_timeout_s)
            msg = parse(raw)
        except (TimeoutError, MessageError) as e:
            self._warn(client, f"no valid hello: {e}")
            await client.ws.close(4000, "expected a hello message")
            return False
        if msg.type != "hello" or msg.get("protocol") != PROTOCOL_VERSION:
            reason = f"this server speaks UI protocol {PROTOCOL_VERSION}; reload the page"
            await client.ws.send(json.dumps({"type": "refused", "reason": reason}))
            await client.ws.close(4001, "protocol mismatch")
            return False
        return True

    def _greet(self, client: _Client) -> None:
        client.send({"type": "welcome", "protocol": PROTOCOL_VERSION, "client_id": client.id,
                     **self.bridge.welcome()})
        for frame in self.bridge.scene_frames():
            client.send(frame)
        transforms = self.bridge.transforms_message()
        if transforms is not None:
            client.send(transforms)
        client.send({"type": "scene_ready"})
        client.ready = True

    async def _on_message(self, client: _Client, raw: str | bytes) -> None:
        try:
            msg = parse(raw)
        except MessageError as e:
            self._warn(client, str(e))
            return
        if msg.type == "ping":
            client.send({"type": "pong", "t": msg.get("t")})
        elif msg.type == "take_control":
            previous, self.controller = self.controller, client.id
            if previous != client.id:
                self.bridge.add_log("info", "Control passed to another tab" if previous is not None
                                    else "A tab took control")
                self._broadcast_control(taken_from=previous)
        elif msg.type == "hello":
            self._warn(client, "a second hello")
        elif msg.type in CONTROL_TYPES and client.id != self.controller:
            self._warn(client, f"{msg.type} refused: viewer {client.id} does not hold control")
            client.send({"type": "refused", "request_id": msg.get("request_id"),
                         "reason": "another viewer holds control; press Take control first"})
        else:
            # Requests run as tasks so that a slow one (planning) never blocks this socket.
            asyncio.create_task(self._run_request(client, msg))

    async def _run_request(self, client: _Client, msg: Any) -> None:
        try:
            await self.bridge.handle(msg, lambda m: client.send(m))
        except Exception:
            log.exception("request %s failed", msg.type)
            client.send({"type": "error", "action": msg.type, "code": "internal",
                         "message": f"the server failed on {msg.type}; see its log"})

    async def _writer(self, client: _Client) -> None:
        try:
            while True:
                await client.ws.send(await client.queue.get())
        except ConnectionClosed:
            pass

    # ----------------------------------------------------------------- Hub
    def broadcast(self, message: dict | bytes, *, droppable: bool = False) -> None:
        """Sends to every browser that has been greeted (call on the server loop)."""
        if isinstance(message, dict):
            message = json.dumps(message, separators=(",", ":"), allow_nan=False)
        for client in list(self._clients.values()):
            if client.ready and not client.send(message, droppable=droppable):
                log.warning("viewer %d fell too far behind; closing it", client.id)
                asyncio.ensure_future(client.ws.close(4002, "too slow"))

    def _broadcast_control(self, taken_from: int | None = None) -> None:
        """Tells every tab who holds control; the tab that lost it and the one that got it are told
        in plain words (``notice``)."""
        for client in list(self._clients.values()):
            you = client.id == self.controller
            notice = ""
            if taken_from is not None and client.id == taken_from:
                notice = "Another tab took control. You are now watching; press Take control to act again."
            elif taken_from is not None and you:
                notice = "You took control. The other tab is now watching."
            client.send({"type": "control", "holder": self.controller, "you": you,
                         "holder_present": self.controller is not None, "notice": notice})

    def _warn(self, client: _Client, reason: str) -> None:
        self.warnings += 1
        log.warning("ignored a message from viewer %d: %s", client.id, reason)

    @property
    def client_count(self) -> int:
        """Browsers connected and greeted."""
        return len(self._clients)


def _file_response(path: Path) -> Response:
    return _bytes_response(path.read_bytes(), mimetypes.guess_type(path.name)[0] or "application/octet-stream")


def _bytes_response(body: bytes, ctype: str) -> Response:
    if ctype.startswith("text/") or ctype.endswith("javascript"):
        ctype += "; charset=utf-8"
    headers = Headers([("Content-Type", ctype), ("Content-Length", str(len(body))),
                       ("Cache-Control", "no-cache"), ("Connection", "close"),
                       ("X-Content-Type-Options", "nosniff")])
    return Response(200, "OK", headers, body)
