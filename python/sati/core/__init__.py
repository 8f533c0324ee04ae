"""Client of the C++ core: start it (:class:`CoreProcess`) or attach to one (:meth:`Core.connect`).

Every op of the protocol schema has a typed method of the same name on :class:`Core` and
:class:`CoreProcess` (service ops here, perception and planning ops from their mixins).
"""

from __future__ import annotations

from typing import Self

from sati.core.client import Transport
from sati.core.perception_api import PerceptionApi
from sati.core.planning_api import (
    CartesianResult,
    PlanningApi,
    PlanResult,
    TimingResult,
    Trajectory,
)
from sati.core.process import CoreProcess as _CoreProcessBase
from sati.core.process import find_core_binary
from sati.core.service_api import ServiceApi


class Core(ServiceApi, PerceptionApi, PlanningApi, Transport):
    """A client of a core that runs elsewhere (docker, another machine, ``sati core serve``)."""

    @classmethod
    def connect(cls, endpoint: str, *, timeout: float = 30.0, connect_timeout: float = 5.0) -> Core:
        """Attaches to a running core and checks its versions.

        Args:
            endpoint: e.g. ``"tcp://127.0.0.1:5757"``.
            timeout: default request time limit, in seconds.
            connect_timeout: time limit for the ``hello`` handshake.

        Raises:
            CoreTimeout: nothing answered at ``endpoint``.
            CoreUnavailable: the core speaks another protocol or is another version.
        """
        core = cls(endpoint, timeout=timeout)
        try:
            core.info = core.handshake(timeout=connect_timeout)
        except Exception:
            core.close()
            raise
        return core

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class CoreProcess(ServiceApi, PerceptionApi, PlanningApi, _CoreProcessBase):
    """A ``sati-core`` subprocess owned by this process, with every op as a method."""


__all__ = ["CartesianResult", "Core", "CoreProcess", "PlanResult", "TimingResult", "Trajectory", "find_core_binary"]
