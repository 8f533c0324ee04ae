"""The package version, which must equal the core's (``hello`` reports it)."""

__version__ = "0.1.0"
