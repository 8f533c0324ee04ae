"""Typed wrappers for the planning ops (placeholder until the planning module lands)."""


class PlanningApi:
    """Mixin of :class:`sati.core.Core` for the planning ops."""
