"""Typed wrappers for the perception ops (placeholder until the perception module lands)."""


class PerceptionApi:
    """Mixin of :class:`sati.core.Core` for the perception ops."""
