"""Typed wrappers for the service ops: hello, ping, shutdown."""

from __future__ import annotations

from typing import Any


class ServiceApi:
    """Mixin of :class:`sati.core.Core` for the core's own ops."""

    # request() comes from sati.core.client.Transport, which every Core class also inherits.
    request: Any

    def hello(self) -> dict[str, Any]:
        """The core's protocol version, core version, capabilities (op names) and pid."""
        return self.request("hello")

    def ping(self, payload: bytes | None = None, *, echo: bool = False, timeout: float | None = None) -> dict[str, Any]:
        """Round trip to the core; with ``payload`` (bytes) also measures a transfer.

        Returns:
            ``core_time_ns``, ``payload_bytes`` and, when ``echo``, ``payload``.
        """
        args: dict[str, Any] = {}
        if payload is not None:
            args["payload"] = payload
        if echo:
            args["echo"] = True
        return self.request("ping", args, timeout=timeout)

    def shutdown(self) -> dict[str, Any]:
        """Asks the core to exit after replying."""
        return self.request("shutdown")
