"""Human-readable names for perceived objects: a colour word and a shape word ("red box")."""

from __future__ import annotations

import colorsys
from collections.abc import Sequence

#: Hue (degrees) of each named colour; the nearest one names a saturated colour.
HUES: tuple[tuple[str, float], ...] = (
    ("red", 0.0), ("orange", 30.0), ("yellow", 55.0), ("green", 120.0), ("cyan", 185.0),
    ("blue", 225.0), ("purple", 280.0), ("pink", 325.0), ("red", 360.0),
)
#: Below this saturation (HSV) a colour is named by its value: white, grey or black.
MIN_SATURATION = 0.25
#: An in-plane aspect ratio (long / short side) at least this makes a "stick".
STICK_ASPECT = 3.0


def colour_name(rgb: Sequence[float]) -> str:
    """The nearest colour word for an RGB colour with components in 0..1."""
    r, g, b = (min(max(float(c), 0.0), 1.0) for c in rgb[:3])
    h, s, v = colorsys.rgb_to_hsv(r, g, b)
    if s < MIN_SATURATION or v < 0.15:
        return "white" if v > 0.8 else "black" if v < 0.25 else "grey"
    hue = h * 360.0
    return min(HUES, key=lambda item: abs(item[1] - hue))[0]


def shape_name(size: Sequence[float], round_footprint: bool = False) -> str:
    """A shape word from the box size (x, y, z) and whether the footprint looked round."""
    long_side, short_side = max(size[0], size[1]), max(min(size[0], size[1]), 1e-6)
    if long_side / short_side >= STICK_ASPECT:
        return "stick"
    if round_footprint:
        return "cylinder"
    if max(size) / max(min(size), 1e-6) < 1.25:
        return "cube"
    return "box"


def unique_names(names: Sequence[str]) -> list[str]:
    """Makes repeated names distinct: "red box", "red box 2", ..."""
    seen: dict[str, int] = {}
    out = []
    for name in names:
        seen[name] = seen.get(name, 0) + 1
        out.append(name if seen[name] == 1 else f"{name} {seen[name]}")
    return out


def is_round(name: str) -> bool:
    """Whether an object's name says it has a round footprint (a cylinder)."""
    return "cylinder" in name.split()
