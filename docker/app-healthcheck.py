#!/usr/bin/env python3
"""Health check of the app container: the GUI serves its page and guards its websocket.

Always: ``GET /`` answers 200 and a websocket to ``/ws`` with a wrong token is refused (403),
so the server is up and does not let just anyone in. With ``SATI_TOKEN`` set (compose passes it
through) also: a websocket with that token is accepted and answers the browser's ``hello`` with
``welcome``, so the server accepts the operator's token and its session answers. Without it the
GUI made up its own token, which this check cannot know, and it says so.

Usage: app-healthcheck.py [PORT [HOST]]   (defaults 7000 127.0.0.1)
"""

from __future__ import annotations

import json
import os
import sys
import urllib.error
import urllib.parse
import urllib.request

from websockets.exceptions import InvalidStatus, WebSocketException
from websockets.sync.client import connect

#: Seconds for each step; the image's HEALTHCHECK allows 10 s in all.
STEP_TIMEOUT_S = 3.0
#: The UI channel's version (sati.gui.messages.PROTOCOL_VERSION; this file runs without sati).
PROTOCOL_VERSION = 1
WRONG_TOKEN = "not-the-token"


class Unhealthy(Exception):
    """The check failed; the message says what a person would notice."""


def page_status(base: str) -> int:
    """HTTP status of ``GET /``."""
    try:
        with urllib.request.urlopen(base + "/", timeout=STEP_TIMEOUT_S) as response:
            return response.status
    except urllib.error.HTTPError as e:
        return e.code


def ws_greeting(base: str, token: str) -> str:
    """Opens ``/ws?token=...`` as a page of this server would and returns the reply type to
    ``hello`` ("welcome" when accepted); raises InvalidStatus when the handshake is refused."""
    url = base.replace("http://", "ws://") + "/ws?" + urllib.parse.urlencode({"token": token})
    with connect(url, origin=base, open_timeout=STEP_TIMEOUT_S, close_timeout=0.5, max_size=None) as ws:
        ws.send(json.dumps({"type": "hello", "protocol": PROTOCOL_VERSION}))
        while True:
            raw = ws.recv(timeout=STEP_TIMEOUT_S)
            if isinstance(raw, str):
                kind = json.loads(raw).get("type")
                if kind in ("welcome", "error", "refused"):
                    return str(kind)


def refused_status(base: str, token: str) -> int | None:
    """The HTTP status that refuses a websocket with ``token``, or None when it is accepted."""
    try:
        ws_greeting(base, token)
    except InvalidStatus as e:
        return e.response.status_code
    return None


def check(host: str, port: int, token: str) -> str:
    """Runs the checks; returns a one-line summary or raises Unhealthy."""
    base = f"http://{host}:{port}"
    try:
        status = page_status(base)
        if status != 200:
            raise Unhealthy(f"GET / answered HTTP {status}")
        wrong = refused_status(base, WRONG_TOKEN)
        if wrong != 403:
            raise Unhealthy("a websocket with a wrong token was " + ("accepted" if wrong is None else f"answered HTTP {wrong}"))
        if not token:
            return "page served, wrong token refused (SATI_TOKEN unset: the GUI's own token is not checked)"
        reply = ws_greeting(base, token)
        if reply != "welcome":
            raise Unhealthy(f"the websocket with SATI_TOKEN answered hello with {reply!r}")
        return "page served, wrong token refused, SATI_TOKEN accepted and greeted"
    except InvalidStatus as e:
        raise Unhealthy(f"the websocket with SATI_TOKEN was refused: HTTP {e.response.status_code}") from None
    except (OSError, WebSocketException, TimeoutError, ValueError) as e:
        raise Unhealthy(f"no answer from the GUI on {host}:{port}: {e}") from None


def main(argv: list[str]) -> int:
    port = int(argv[1]) if len(argv) > 1 else 7000
    host = argv[2] if len(argv) > 2 else "127.0.0.1"
    try:
        summary = check(host, port, os.environ.get("SATI_TOKEN", ""))
    except Unhealthy as e:
        print(f"sati app: unhealthy: {e}", file=sys.stderr)
        return 1
    print(f"sati app: healthy: {summary}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
