"""Errors raised by the SATI client."""

from __future__ import annotations


class CoreError(Exception):
    """The core answered a request with an error reply.

    Attributes:
        code: machine-readable error code from the protocol schema (``"unreachable"``,
            ``"invalid_argument"``, ...).
        message: a sentence a person understands.
    """

    def __init__(self, code: str, message: str) -> None:
        super().__init__(f"{code}: {message}")
        self.code = code
        self.message = message


class CoreUnavailable(CoreError):
    """The core cannot be started or reached (binary missing, version mismatch, ...)."""

    def __init__(self, message: str) -> None:
        super().__init__("core_unavailable", message)


class CoreDied(CoreError):
    """The core process exited while a request was in flight; the next call restarts it."""

    def __init__(self, message: str) -> None:
        super().__init__("core_died", message)


class CoreTimeout(CoreError):
    """The core did not answer within the request's timeout."""

    def __init__(self, message: str) -> None:
        super().__init__("core_timeout", message)
