"""Who may open the GUI's websocket: the access token and the Origin / Host checks.

Bound to a loopback address, the GUI needs no token (only this machine can reach it) but
still checks that the page's Origin and the Host header name this server, so that a web page
on another site (or a DNS-rebinding trick) cannot drive the robot from a local browser.
Bound to any other address it also requires the access token printed in the URL
(``?token=...``, as Jupyter does).
"""

from __future__ import annotations

import hmac
import ipaddress
import secrets
from dataclasses import dataclass
from urllib.parse import parse_qs, urlsplit

LOOPBACK_NAMES = ("127.0.0.1", "localhost", "::1", "[::1]")


def is_loopback(host: str) -> bool:
    """True when ``host`` (a name or an address) is only reachable from this machine."""
    if host in ("localhost",):
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def new_token() -> str:
    """A fresh random access token (URL-safe, 192 bits)."""
    return secrets.token_urlsafe(24)


@dataclass(frozen=True)
class AccessPolicy:
    """What a websocket handshake must carry.

    Attributes:
        host: the address the server listens on.
        port: its port.
        token: the access token, or None when none is required (loopback binding).
    """

    host: str
    port: int
    token: str | None

    @classmethod
    def for_bind(cls, host: str, port: int, token: str | None = None) -> AccessPolicy:
        """The policy for listening on ``host:port``: a token is made when it is not loopback."""
        if token is None and not is_loopback(host):
            token = new_token()
        return cls(host, port, token)

    def token_ok(self, request_path: str) -> bool:
        """Whether ``request_path`` carries the access token (always true when none is needed)."""
        if self.token is None:
            return True
        given = parse_qs(urlsplit(request_path).query).get("token", [""])[0]
        return hmac.compare_digest(given.encode(), self.token.encode())

    def check(self, request_path: str, origin: str | None, host_header: str | None) -> str | None:
        """Returns None when the handshake may proceed, else the reason it is refused."""
        if not self.token_ok(request_path):
            return "missing or wrong access token"
        if not host_header:
            return "missing Host header"
        if self.token is None and _hostname(host_header) not in LOOPBACK_NAMES:
            return f"Host {host_header!r} is not this loopback server"
        if not origin:
            return "missing Origin header"
        parts = urlsplit(origin)
        if parts.scheme not in ("http", "https") or parts.netloc.lower() != host_header.lower():
            return f"Origin {origin!r} does not match Host {host_header!r}"
        return None

    def url(self, display_host: str | None = None) -> str:
        """The URL to open, with the token when one is required."""
        host = display_host or self.host
        if host in ("0.0.0.0", "::", ""):
            host = "127.0.0.1"
        if ":" in host and not host.startswith("["):
            host = f"[{host}]"
        base = f"http://{host}:{self.port}/"
        return base + (f"?token={self.token}" if self.token else "")


def _hostname(host_header: str) -> str:
    h = host_header.lower()
    if h.startswith("["):
        return h[: h.index("]") + 1] if "]" in h else h
    return h.rsplit(":", 1)[0] if ":" in h else h
