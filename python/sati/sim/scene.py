"""Scene files: the table and the objects on it, read from TOML and checked field by field.

A scene is data (``python/sati/scenes/<name>.toml``, format in ``docs/simulation.md``);
:func:`load_scene` turns it into a :class:`SceneSpec` or raises :class:`SceneError` with a
message that names the file, the entry and the field at fault.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

SCENES_DIR = Path(__file__).resolve().parents[1] / "scenes"

#: Widest object the Panda gripper closes on: 8 cm opening minus 5 mm of margin.
MAX_GRASP_WIDTH = 0.075
#: Narrowest object the gripper can still hold firmly.
MIN_GRASP_WIDTH = 0.01

SHAPES = ("box", "cylinder")


class SceneError(ValueError):
    """A scene file cannot be used; the message names the file, entry and field at fault."""


@dataclass(frozen=True)
class TableSpec:
    """The table: a box whose top face is at ``top_z``.

    Attributes:
        center_xy: centre of the top face in world frame (m).
        size: extent along world x and y (m).
        top_z: height of the top face (m).
        colour: RGBA in [0, 1].
        friction: lateral friction coefficient.
    """

    center_xy: tuple[float, float] = (0.625, 0.0)
    size: tuple[float, float] = (0.55, 1.0)
    top_z: float = 0.75
    colour: tuple[float, float, float, float] = (0.62, 0.52, 0.42, 1.0)
    friction: float = 0.8


@dataclass(frozen=True)
class ObjectSpec:
    """One rigid object resting on the table.

    Attributes:
        name: unique id in the scene (``"red_box"``); ground truth only.
        shape: ``"box"`` or ``"cylinder"`` (axis vertical).
        size: box (sx, sy, sz) or cylinder (diameter, diameter, height), metres, in the
            object's frame (z up).
        colour: RGBA in [0, 1].
        position_xy: nominal position of the centre on the table, world frame (m).
        yaw: nominal rotation about world z (rad).
        mass: kg.
        friction: lateral friction coefficient.
        graspable: when true, the narrow horizontal side must fit the gripper.
    """

    name: str
    shape: str
    size: tuple[float, float, float]
    colour: tuple[float, float, float, float]
    position_xy: tuple[float, float]
    yaw: float = 0.0
    mass: float = 0.1
    friction: float = 1.0
    graspable: bool = True

    @property
    def half_height(self) -> float:
        """Half the height (m): the centre's height above the surface it rests on."""
        return self.size[2] / 2


@dataclass(frozen=True)
class RandomiseSpec:
    """Seeded jitter of the nominal object poses (seed 0 still jitters; see ``enabled``).

    Attributes:
        position: uniform jitter of x and y, ± metres.
        yaw: uniform jitter of the yaw, ± radians.
        min_gap: clearance kept between the footprints of any two objects (m).
        margin: clearance kept between an object's footprint and the table edge (m).
        enabled: false keeps the nominal poses for every seed.
    """

    position: float = 0.0
    yaw: float = 0.0
    min_gap: float = 0.03
    margin: float = 0.05
    enabled: bool = True


@dataclass(frozen=True)
class SceneSpec:
    """A whole scene: table, objects and how their poses are randomised."""

    name: str
    description: str
    table: TableSpec
    objects: tuple[ObjectSpec, ...]
    randomise: RandomiseSpec
    source: str = "<memory>"

    def object(self, name: str) -> ObjectSpec:
        """The object called ``name``; raises KeyError naming the known objects."""
        for obj in self.objects:
            if obj.name == name:
                return obj
        known = ", ".join(o.name for o in self.objects)
        raise KeyError(f"no object {name!r} in scene {self.name!r} (objects: {known})")


def available_scenes() -> list[str]:
    """Names of the scene files shipped with the package."""
    return sorted(p.stem for p in SCENES_DIR.glob("*.toml"))


def load_scene(scene: str | Path) -> SceneSpec:
    """Reads and checks a scene.

    Args:
        scene: a packaged scene name (``"default"``) or a path to a ``.toml`` file.

    Returns:
        The checked scene.

    Raises:
        SceneError: the file is missing, is not TOML, or a field is missing, unknown or out
            of range; the message names the file and the field.
    """
    if str(scene) == "random":
        raise SceneError(
            "the 'random' scene is generated, not a file: use Simulation('random', seed=N) or "
            "sati.sim.scene_generator.generate_scene(N)"
        )
    path = Path(scene)
    if path.suffix != ".toml" and not path.exists():
        path = SCENES_DIR / f"{scene}.toml"
        if not path.exists():
            raise SceneError(
                f"no scene named {str(scene)!r} in {SCENES_DIR} "
                f"(available: {', '.join(available_scenes())})"
            )
    if not path.exists():
        raise SceneError(f"scene file {path} does not exist")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as err:
        raise SceneError(f"{path}: not valid TOML: {err}") from None
    return parse_scene(data, source=str(path))


def parse_scene(data: dict[str, Any], *, source: str = "<memory>") -> SceneSpec:
    """Checks a scene given as the dictionary a TOML file parses to (see :func:`load_scene`).

    Raises:
        SceneError: as :func:`load_scene`.
    """
    r = _Reader(source)
    r.keys(data, "top level", {"scene", "table", "randomise", "objects"})
    head = r.table(data, "scene", "top level", required=False)
    r.keys(head, "[scene]", {"name", "description"})
    table = _parse_table(r, r.table(data, "table", "top level", required=False))
    randomise = _parse_randomise(r, r.table(data, "randomise", "top level", required=False))
    raw_objects = data.get("objects")
    if not isinstance(raw_objects, list) or not raw_objects:
        raise SceneError(f"{source}: needs at least one [[objects]] entry")
    objects = tuple(_parse_object(r, raw, i) for i, raw in enumerate(raw_objects))
    names = [o.name for o in objects]
    for name in names:
        if names.count(name) > 1:
            raise SceneError(f"{source}: two objects are named {name!r}; names must be unique")
    return SceneSpec(
        name=r.string(head, "name", "[scene]", default=Path(source).stem),
        description=r.string(head, "description", "[scene]", default=""),
        table=table,
        objects=objects,
        randomise=randomise,
        source=source,
    )


def _parse_table(r: _Reader, raw: dict[str, Any]) -> TableSpec:
    where = "[table]"
    r.keys(raw, where, {"center", "size", "top_z", "colour", "friction"})
    d = TableSpec()
    return TableSpec(
        center_xy=r.vector(raw, "center", where, 2, default=d.center_xy),
        size=r.vector(raw, "size", where, 2, default=d.size, positive=True),
        top_z=r.number(raw, "top_z", where, default=d.top_z, positive=True),
        colour=r.colour(raw, "colour", where, default=d.colour),
        friction=r.number(raw, "friction", where, default=d.friction, positive=True),
    )


def _parse_randomise(r: _Reader, raw: dict[str, Any]) -> RandomiseSpec:
    where = "[randomise]"
    r.keys(raw, where, {"position", "yaw", "min_gap", "margin", "enabled"})
    d = RandomiseSpec()
    enabled = raw.get("enabled", d.enabled)
    if not isinstance(enabled, bool):
        raise SceneError(f"{r.source}: {where}: 'enabled' must be true or false")
    return RandomiseSpec(
        position=r.number(raw, "position", where, default=d.position, non_negative=True),
        yaw=r.number(raw, "yaw", where, default=d.yaw, non_negative=True),
        min_gap=r.number(raw, "min_gap", where, default=d.min_gap, non_negative=True),
        margin=r.number(raw, "margin", where, default=d.margin, non_negative=True),
        enabled=enabled,
    )


_OBJECT_KEYS = {
    "name", "shape", "size", "colour", "position", "yaw", "mass", "friction", "graspable"
}  # fmt: skip


def _parse_object(r: _Reader, raw: Any, index: int) -> ObjectSpec:
    where = f"objects[{index}]"
    if not isinstance(raw, dict):
        raise SceneError(f"{r.source}: {where} must be a table ([[objects]])")
    name = r.string(raw, "name", where)
    where = f"objects[{index}] ({name!r})"
    r.keys(raw, where, _OBJECT_KEYS)
    shape = r.string(raw, "shape", where)
    if shape not in SHAPES:
        raise SceneError(
            f"{r.source}: {where}: 'shape' must be one of {', '.join(SHAPES)}, got {shape!r}"
        )
    if shape == "cylinder":
        dims = r.vector(raw, "size", where, 2, positive=True)
        size = (dims[0], dims[0], dims[1])
    else:
        size = r.vector(raw, "size", where, 3, positive=True)
    graspable = raw.get("graspable", True)
    if not isinstance(graspable, bool):
        raise SceneError(f"{r.source}: {where}: 'graspable' must be true or false")
    narrow = min(size[0], size[1])
    if graspable and not MIN_GRASP_WIDTH <= narrow <= MAX_GRASP_WIDTH:
        raise SceneError(
            f"{r.source}: {where}: its narrow side is {narrow * 100:.1f} cm; a graspable "
            f"object must be {MIN_GRASP_WIDTH * 100:.0f}–{MAX_GRASP_WIDTH * 100:.1f} cm wide "
            "for the Panda gripper (8 cm opening), or set graspable = false"
        )
    obj = ObjectSpec(
        name=name,
        shape=shape,
        size=size,
        colour=r.colour(raw, "colour", where),
        position_xy=r.vector(raw, "position", where, 2),
        yaw=r.number(raw, "yaw", where, default=0.0),
        mass=r.number(raw, "mass", where, default=0.1, positive=True),
        friction=r.number(raw, "friction", where, default=1.0, positive=True),
        graspable=graspable,
    )
    return obj


class _Reader:
    """Typed field access that raises :class:`SceneError` naming source, entry and field."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, where: str, key: str, expected: str, got: Any) -> SceneError:
        if got is None:
            return SceneError(f"{self.source}: {where}: {key!r} is missing ({expected})")
        return SceneError(f"{self.source}: {where}: {key!r} must be {expected}, got {got!r}")

    def keys(self, raw: dict[str, Any], where: str, allowed: set[str]) -> None:
        unknown = sorted(set(raw) - allowed)
        if unknown:
            raise SceneError(
                f"{self.source}: {where}: unknown key {unknown[0]!r} "
                f"(expected one of: {', '.join(sorted(allowed))})"
            )

    def table(self, raw: dict[str, Any], key: str, where: str, *, required: bool) -> dict:
        value = raw.get(key)
        if value is None and not required:
            return {}
        if not isinstance(value, dict):
            raise self.fail(where, key, "a table", value)
        return value

    def string(self, raw: dict[str, Any], key: str, where: str, *, default: str | None = None):
        value = raw.get(key, default)
        if not isinstance(value, str) or (not value.strip() and default != ""):
            raise self.fail(where, key, "a non-empty string", value)
        return value

    def number(self, raw, key, where, *, default=None, positive=False, non_negative=False):
        value = raw.get(key, default)
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        ok = ok and math.isfinite(value)
        if ok and positive and value <= 0:
            ok = False
        if ok and non_negative and value < 0:
            ok = False
        if not ok:
            kind = (
                "a positive number" if positive else "a number ≥ 0" if non_negative else "a number"
            )
            raise self.fail(where, key, kind, value)
        return float(value)

    def vector(self, raw, key, where, n: int, *, default=None, positive=False) -> tuple:
        value = raw.get(key, default)
        ok = isinstance(value, (list, tuple)) and len(value) == n
        ok = ok and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            for v in value
        )
        if ok and positive:
            ok = all(v > 0 for v in value)
        if not ok:
            kind = f"{n} {'positive ' if positive else ''}numbers (metres)"
            raise self.fail(where, key, kind, value)
        return tuple(float(v) for v in value)

    def colour(self, raw, key, where, *, default=None) -> tuple[float, float, float, float]:
        value = raw.get(key, default)
        ok = isinstance(value, (list, tuple)) and len(value) in (3, 4)
        ok = ok and all(isinstance(v, (int, float)) and 0.0 <= v <= 1.0 for v in value)
        if not ok:
            raise self.fail(where, key, "3 or 4 numbers in [0, 1] (RGB or RGBA)", value)
        rgba = [float(v) for v in value] + [1.0] * (4 - len(value))
        return (rgba[0], rgba[1], rgba[2], rgba[3])
