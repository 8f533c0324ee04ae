"""What the task layer reads from the engine: the perceived layout and the held object."""

from __future__ import annotations

from typing import Any

from sati.tasks.layout import Layout, Placed, placed_from, table_from


def perceived(session: Any) -> tuple[Layout, Placed | None]:
    """The layout the engine perceives now, and the object in the hand (None when empty).

    Args:
        session: a ``sati.engine.Session`` (``objects()``, ``table()`` and ``held`` are read).

    Raises:
        ValueError: no table has been perceived.
    """
    layout = Layout.from_perceived(session.objects(), table_from(session.table()))
    held = session.held
    return layout, None if held is None else placed_from(held)
