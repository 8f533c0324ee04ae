"""Plain-data views of engine values for the UI channel (JSON-ready dicts)."""

from __future__ import annotations

import dataclasses
import enum
import math
from typing import Any

import numpy as np


def to_plain(value: Any) -> Any:
    """Dataclasses, enums, numpy values, tuples -> JSON-ready dicts, strings, floats, lists.

    Non-finite floats become None (JSON has no NaN).
    """
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: to_plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, enum.Enum):
        return to_plain(value.value)
    if isinstance(value, dict):
        return {str(k): to_plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_plain(value.tolist())
    if isinstance(value, np.generic):
        return to_plain(value.item())
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, (str, int, bool)) or value is None:
        return value
    return str(value)


def object_dict(obj: Any) -> dict[str, Any]:
    """A perceived object as the browser sees it: id, name, position, orientation, size, color."""
    return {
        "id": str(obj.id),
        "name": str(obj.name),
        "position": [float(v) for v in obj.position],
        "orientation": [float(v) for v in obj.orientation],
        "size": [float(v) for v in obj.size],
        "color": [float(v) for v in obj.color],
    }
