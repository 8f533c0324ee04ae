"""SATI: a supervised-autonomy telemanipulation interface.

The C++ core (``sati-core``: perception with PCL, planning with OMPL and FCL) runs as its own
process and serves msgpack requests over ZeroMQ; this package holds the client
(:mod:`sati.core`), the pybullet simulation, the supervised-autonomy engine, the browser GUI
and the ``sati`` command line.
"""

from sati.errors import CoreDied, CoreError, CoreTimeout, CoreUnavailable
from sati.version import __version__

__all__ = ["CoreDied", "CoreError", "CoreTimeout", "CoreUnavailable", "__version__"]
