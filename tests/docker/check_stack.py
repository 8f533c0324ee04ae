#!/usr/bin/env python3
"""Checks a running `docker compose` stack of SATI as a user would (run by `make test-docker`).

Waits (polling, with a deadline) until both containers are healthy, then: the app's log shows
one URL to open, on 127.0.0.1 with the token (the README's grep); the GUI page loads
with the token; a websocket without the token, or with a wrong one, is refused; `sati core ping`
from the app container reaches the core; one pick through the websocket, as the browser sends
it, runs until the state is "tooled". Prints one line per check and exits non-zero on the first
failure, with the containers' recent logs.

Usage: check_stack.py --project NAME --port PORT --token TOKEN [--compose-file FILE]
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import time
import urllib.error
import urllib.parse
import urllib.request
from pathlib import Path

from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect

REPO = Path(__file__).resolve().parents[2]
SERVICES = ("core", "app")
#: Seconds until both containers must be healthy (the app's start period is 90 s).
HEALTHY_TIMEOUT_S = 240.0
#: Seconds one pick may take, realtime simulation included.
PICK_TIMEOUT_S = 180.0
STEP_TIMEOUT_S = 15.0
PROTOCOL_VERSION = 1


class CheckFailed(Exception):
    """A check failed; the message says what a user would have seen."""


class Stack:
    """`docker compose` commands on one project."""

    def __init__(self, project: str, compose_file: Path) -> None:
        self.base = ["docker", "compose", "-p", project, "-f", str(compose_file)]

    def run(self, *args: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
        return subprocess.run([*self.base, *args], capture_output=True, text=True, timeout=timeout,
                              check=False)

    def health(self, service: str) -> str:
        """The container's health status ("starting", "healthy", ...) or why there is none."""
        ids = self.run("ps", "-a", "-q", service).stdout.split()
        if not ids:
            return "no container"
        out = subprocess.run(
            ["docker", "inspect", "-f", "{{.State.Status}} {{.State.Health.Status}}", ids[0]],
            capture_output=True, text=True, timeout=30, check=False)
        status, _, health = out.stdout.strip().partition(" ")
        return health if status == "running" else status or out.stderr.strip()

    def logs(self) -> str:
        return self.run("logs", "--no-color", "--tail", "40").stdout


def wait_healthy(stack: Stack) -> float:
    """Polls until every service is healthy; returns the seconds it took."""
    start = time.monotonic()
    while True:
        states = {s: stack.health(s) for s in SERVICES}
        if all(v == "healthy" for v in states.values()):
            return time.monotonic() - start
        broken = {s: v for s, v in states.items() if v in ("unhealthy", "exited", "dead", "no container")}
        if broken or time.monotonic() - start > HEALTHY_TIMEOUT_S:
            raise CheckFailed(f"containers not healthy after {time.monotonic() - start:.0f} s: {states}")
        time.sleep(1.0)  # a poll interval, not a wait for the outcome


def check_page(base: str, token: str) -> None:
    url = f"{base}/?{urllib.parse.urlencode({'token': token})}"
    with urllib.request.urlopen(url, timeout=STEP_TIMEOUT_S) as response:
        body = response.read().decode("utf-8", "replace")
        if response.status != 200 or "<html" not in body.lower():
            raise CheckFailed(f"GET {url} answered {response.status} without a page")


def ws_url(base: str, token: str | None) -> str:
    query = f"?{urllib.parse.urlencode({'token': token})}" if token is not None else ""
    return base.replace("http://", "ws://") + "/ws" + query


def check_printed_url(stack: Stack, token: str) -> str:
    """The README's `docker compose logs app | grep -o 'http://[^ ]*token=[^ ]*'` finds one URL,
    on 127.0.0.1 (where compose publishes the port) and with the token."""
    log = stack.run("logs", "--no-color", "app").stdout
    urls = [u for line in log.splitlines() for u in re.findall(r"http://[^ ]*token=[^ ]*", line)]
    if len(set(urls)) != 1:
        raise CheckFailed(f"the app's log shows {len(set(urls))} URLs, not one: {sorted(set(urls))}")
    parts = urllib.parse.urlsplit(urls[0])
    if parts.hostname != "127.0.0.1" or urllib.parse.parse_qs(parts.query).get("token") != [token]:
        raise CheckFailed(f"the printed URL {urls[0]} is not http://127.0.0.1:...?token=<SATI_TOKEN>")
    return urls[0].replace(token, "<token>")


def check_refused(base: str, token: str | None) -> int:
    """The HTTP status refusing a websocket with ``token`` (None: no token at all)."""
    try:
        with connect(ws_url(base, token), origin=base, open_timeout=STEP_TIMEOUT_S):
            pass
    except InvalidStatus as e:
        if e.response.status_code != 403:
            raise CheckFailed(f"a websocket with token {token!r} got HTTP {e.response.status_code}, not 403") from None
        return 403
    raise CheckFailed(f"a websocket with token {token!r} was accepted")


def check_core_ping(stack: Stack) -> str:
    done = stack.run("exec", "-T", "app", "sati", "core", "ping", "--endpoint", "tcp://core:5757", "--count", "5")
    if done.returncode != 0:
        raise CheckFailed(f"sati core ping in the app container failed: {done.stderr.strip() or done.stdout.strip()}")
    return done.stdout.strip().splitlines()[-1]


def receive(ws, deadline: float) -> dict:
    """The next JSON text message (binary scene frames are skipped)."""
    while True:
        left = deadline - time.monotonic()
        if left <= 0:
            raise TimeoutError
        raw = ws.recv(timeout=left)
        if isinstance(raw, str):
            return json.loads(raw)


def check_pick(base: str, token: str) -> str:
    """Picks the first object the engine accepts, through the websocket; returns its name."""
    with connect(ws_url(base, token), origin=base, open_timeout=STEP_TIMEOUT_S, max_size=None) as ws:
        ws.send(json.dumps({"type": "hello", "protocol": PROTOCOL_VERSION}))
        deadline = time.monotonic() + STEP_TIMEOUT_S
        welcome = receive(ws, deadline)
        while welcome.get("type") != "welcome":
            welcome = receive(ws, deadline)
        state = welcome.get("state")
        objects = welcome.get("objects") or []
        if not objects:
            raise CheckFailed("the GUI shows no objects to pick")
        ws.send(json.dumps({"type": "take_control"}))
        tried = []
        for obj in objects:
            ws.send(json.dumps({"type": "action", "action": "pick", "args": {"id": obj["id"]}}))
            deadline = time.monotonic() + PICK_TIMEOUT_S
            while True:
                try:
                    msg = receive(ws, deadline)
                except TimeoutError:
                    raise CheckFailed(f"pick {obj['name']}: no result within {PICK_TIMEOUT_S:.0f} s "
                                      f"(last state {state!r})") from None
                if msg.get("type") == "state":
                    state = msg.get("state")
                    if state == "tooled":
                        return obj.get("name", obj["id"])
                elif msg.get("type") == "error" or (msg.get("type") == "action_result" and msg.get("state") != "tooled"):
                    tried.append(f"{obj.get('name')}: {msg.get('message') or msg.get('result')}")
                    break
                elif msg.get("type") == "action_result":
                    return obj.get("name", obj["id"])
        raise CheckFailed("no object could be picked: " + "; ".join(tried))


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--project", required=True)
    parser.add_argument("--port", type=int, required=True)
    parser.add_argument("--token", required=True)
    parser.add_argument("--compose-file", type=Path, default=REPO / "compose.yaml")
    args = parser.parse_args(argv)
    stack = Stack(args.project, args.compose_file)
    base = f"http://127.0.0.1:{args.port}"
    steps = [
        ("both containers healthy", lambda: f"after {wait_healthy(stack):.0f} s"),
        ("one URL printed, usable from the host", lambda: check_printed_url(stack, args.token)),
        ("GUI page with the token", lambda: check_page(base, args.token) or "HTTP 200"),
        ("websocket without a token refused", lambda: f"HTTP {check_refused(base, None)}"),
        ("websocket with a wrong token refused", lambda: f"HTTP {check_refused(base, 'wrong-' + args.token)}"),
        ("sati core ping from the app container", lambda: check_core_ping(stack)),
        ("pick through the websocket until tooled", lambda: f"picked {check_pick(base, args.token)}"),
    ]
    passed = 0
    for name, step in steps:
        start = time.monotonic()
        try:
            detail = step()
        except (CheckFailed, OSError, TimeoutError, subprocess.TimeoutExpired, urllib.error.URLError) as e:
            print(f"FAIL {name}: {e}", flush=True)
            print(stack.logs(), file=sys.stderr)
            print(f"docker: {passed} passed, 1 failed")
            return 1
        passed += 1
        print(f"ok   {name}: {detail} ({time.monotonic() - start:.1f} s)", flush=True)
    print(f"docker: {passed} passed, 0 failed")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
