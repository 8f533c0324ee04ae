"""Seeded random scenes: 3–10 cubes, boxes, sticks and cylinders on the default table.

``generate_scene(seed)`` draws the number of objects, their kinds, sizes, densities, friction
and colours, then places them one by one (largest first) by rejection: every object within
reach of at least one arm (:mod:`sati.sim.reach`), on the table with a margin, its footprint
apart from the others, and room for the open fingers and the hand of a top-down grasp
(:mod:`sati.sim.grasp_clearance`). The result is an ordinary :class:`SceneSpec` with fixed
poses. The same seed always gives the same scene. Distributions: ``docs/simulation.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sati.sim.grasp_clearance import GraspClearance, grasp_blockers
from sati.sim.placement import Placement, footprint, polygon_distance
from sati.sim.reach import ReachParams, arms_reaching
from sati.sim.scene import (
    MAX_GRASP_WIDTH,
    MIN_GRASP_WIDTH,
    ObjectSpec,
    RandomiseSpec,
    SceneError,
    SceneSpec,
    TableSpec,
)

#: The scene name that asks :class:`~sati.sim.Simulation` for a generated scene.
RANDOM_SCENE = "random"
#: The kinds of object the generator draws.
KINDS = ("cube", "box", "stick", "cylinder")
#: Distinct colours with the words a person (and the engine's namer) uses for them.
PALETTE: tuple[tuple[str, tuple[float, float, float, float]], ...] = (
    ("red", (0.85, 0.12, 0.10, 1.0)), ("green", (0.15, 0.70, 0.20, 1.0)),
    ("blue", (0.10, 0.20, 0.85, 1.0)), ("yellow", (0.95, 0.85, 0.10, 1.0)),
    ("orange", (0.95, 0.50, 0.05, 1.0)), ("purple", (0.55, 0.20, 0.70, 1.0)),
    ("cyan", (0.10, 0.80, 0.85, 1.0)), ("pink", (0.95, 0.35, 0.65, 1.0)),
    ("grey", (0.62, 0.62, 0.62, 1.0)), ("black", (0.12, 0.12, 0.12, 1.0)),
)  # fmt: skip
#: Candidate positions drawn per object before the whole scene is drawn again.
ATTEMPTS_PER_OBJECT = 300
#: Whole scenes drawn before the generator gives up.
MAX_SCENE_DRAWS = 10


@dataclass(frozen=True)
class GeneratorParams:
    """The distributions of a random scene; every range is (low, high), drawn uniformly.

    Attributes:
        min_objects, max_objects: number of objects, drawn uniformly (inclusive), 1..10.
        kinds: the kinds drawn from, uniformly (subset of :data:`KINDS`).
        max_sticks: at most this many sticks (long tools) per scene; further stick draws
            are drawn again from the other kinds.
        cube_edge: edge of a cube (m).
        box_width: narrow horizontal side of a box (m).
        box_aspect: long / narrow horizontal side of a box.
        box_height: height of a box (m), at most ``max_slenderness`` × its narrow side.
        stick_length: length of a stick (m); it lies flat.
        stick_width: square cross-section side of a stick (m).
        cylinder_diameter: diameter of an upright cylinder (m).
        cylinder_height: height of a cylinder (m), at most ``max_slenderness`` × diameter.
        max_slenderness: height / narrow side bound, so that objects stand stably.
        density: kg/m³ (wood to dense plastic); mass = density × volume.
        friction: lateral friction coefficient.
        min_gap: clearance between any two footprints (m).
        table_margin: clearance between a footprint and the table edge (m).
        reach: the reach criterion of each arm.
        clearance: the room a top-down grasp needs.
    """

    min_objects: int = 3
    max_objects: int = 10
    kinds: tuple[str, ...] = KINDS
    max_sticks: int = 2
    cube_edge: tuple[float, float] = (0.035, 0.06)
    box_width: tuple[float, float] = (0.035, 0.065)
    box_aspect: tuple[float, float] = (1.3, 2.2)
    box_height: tuple[float, float] = (0.035, 0.09)
    stick_length: tuple[float, float] = (0.18, 0.28)
    stick_width: tuple[float, float] = (0.03, 0.04)
    cylinder_diameter: tuple[float, float] = (0.04, 0.065)
    cylinder_height: tuple[float, float] = (0.05, 0.12)
    max_slenderness: float = 2.0
    density: tuple[float, float] = (400.0, 900.0)
    friction: tuple[float, float] = (0.7, 1.0)
    min_gap: float = 0.03
    table_margin: float = 0.05
    reach: ReachParams = field(default_factory=ReachParams)
    clearance: GraspClearance = field(default_factory=GraspClearance)

    def __post_init__(self) -> None:
        _check_params(self)


def generate_scene(seed: int, params: GeneratorParams | None = None) -> SceneSpec:
    """A random scene (see the module docstring) on the default table.

    Args:
        seed: a non-negative integer; the same seed (and params) gives the same scene.
        params: the distributions; defaults documented in :class:`GeneratorParams`.

    Returns:
        A scene named ``"random"`` whose objects have fixed poses (``randomise`` disabled).

    Raises:
        SceneError: the seed is not a non-negative integer, or no scene satisfying every
            constraint was found (only with params that crowd the table).
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise SceneError(f"random scene: the seed must be a non-negative integer, got {seed!r}")
    params = params or GeneratorParams()
    table = TableSpec()
    rng = np.random.default_rng(int(seed))
    for _ in range(MAX_SCENE_DRAWS):
        objects = _draw_objects(rng, params)
        placed = _place(rng, objects, table, params)
        if placed is not None:
            return SceneSpec(
                name=RANDOM_SCENE,
                description=f"{len(placed)} random objects (seed {int(seed)})",
                table=table,
                objects=tuple(placed),
                randomise=RandomiseSpec(
                    enabled=False, min_gap=params.min_gap, margin=params.table_margin
                ),
                source=f"random scene (seed {int(seed)})",
            )
    raise SceneError(
        f"random scene (seed {int(seed)}): could not place {params.max_objects} objects in reach "
        f"with {params.min_gap} m between them; use fewer or smaller objects"
    )


# -- drawing the objects -------------------------------------------------------------------


def _draw_objects(rng: np.random.Generator, p: GeneratorParams) -> list[ObjectSpec]:
    count = int(rng.integers(p.min_objects, p.max_objects + 1))
    colours = rng.permutation(len(PALETTE))[:count]
    objects = []
    sticks = 0
    for index in colours:
        kind = p.kinds[int(rng.integers(len(p.kinds)))]
        others = [k for k in p.kinds if k != "stick"]
        if kind == "stick" and sticks >= p.max_sticks and others:
            kind = others[int(rng.integers(len(others)))]
        sticks += kind == "stick"
        word, rgba = PALETTE[int(index)]
        shape, size = _draw_size(rng, kind, p)
        volume = size[0] * size[1] * size[2] * (math.pi / 4 if shape == "cylinder" else 1.0)
        objects.append(ObjectSpec(
            name=f"{word}_{kind}", shape=shape, size=size, colour=rgba, position_xy=(0.0, 0.0),
            mass=round(max(0.01, volume * rng.uniform(*p.density)), 3),
            friction=round(float(rng.uniform(*p.friction)), 2),
        ))  # fmt: skip
    # Largest footprints first: they are the hardest to fit.
    return sorted(objects, key=lambda o: -o.size[0] * o.size[1])


def _draw_size(rng: np.random.Generator, kind: str, p: GeneratorParams):
    def u(bounds: tuple[float, float]) -> float:
        return round(float(rng.uniform(*bounds)), 3)  # whole millimetres

    def mm(*values: float) -> tuple[float, float, float]:
        return tuple(round(v, 3) for v in values)  # type: ignore[return-value]

    if kind == "cube":
        edge = u(p.cube_edge)
        return "box", mm(edge, edge, edge)
    if kind == "box":
        width = u(p.box_width)
        height = min(u(p.box_height), p.max_slenderness * width)
        return "box", mm(width, width * float(rng.uniform(*p.box_aspect)), height)
    if kind == "stick":
        side = u(p.stick_width)
        return "box", mm(u(p.stick_length), side, side)
    diameter = u(p.cylinder_diameter)
    height = min(u(p.cylinder_height), p.max_slenderness * diameter)
    return "cylinder", mm(diameter, diameter, height)


# -- placing them --------------------------------------------------------------------------


def _place(rng, objects: list[ObjectSpec], table: TableSpec, p: GeneratorParams):
    lo = np.subtract(table.center_xy, np.divide(table.size, 2)) + p.table_margin
    hi = np.add(table.center_xy, np.divide(table.size, 2)) - p.table_margin
    placed: list[tuple[ObjectSpec, Placement]] = []
    for obj in objects:
        for _ in range(ATTEMPTS_PER_OBJECT):
            x, y = rng.uniform(lo, hi)
            where = Placement(round(float(x), 4), round(float(y), 4),
                              round(float(rng.uniform(-math.pi / 2, math.pi / 2)), 4))  # fmt: skip
            if _fits(obj, where, placed, lo, hi, p):
                placed.append((obj, where))
                break
        else:
            return None
    return [_at(o, w) for o, w in placed]


def _fits(obj, where: Placement, placed, lo, hi, p: GeneratorParams) -> bool:
    if not arms_reaching(where.x, where.y, p.reach):
        return False
    outline = footprint(obj, where)
    if np.any(outline < lo) or np.any(outline > hi):
        return False
    near = _near(obj, where, placed, p)
    if any(polygon_distance(outline, footprint(o, w)) < p.min_gap for o, w in near):
        return False
    # The new object must be graspable among its neighbours, and leave each of them so.
    if grasp_blockers(obj, where, near, p.clearance):
        return False
    return not any(
        grasp_blockers(o, w, [*_near(o, w, placed, p, skip=o), (obj, where)], p.clearance)
        for o, w in near
    )


def _near(obj: ObjectSpec, where: Placement, placed, p: GeneratorParams, skip=None):
    """The placed objects close enough to ``obj`` to matter for the gap or a grasp."""
    g = p.clearance
    keep_out = math.hypot(g.hand_length / 2 + g.margin, g.hand_width / 2 + g.margin)
    reach = max(keep_out, p.min_gap) + _radius(obj)
    return [
        (o, w) for o, w in placed
        if o is not skip and math.hypot(w.x - where.x, w.y - where.y) < reach + _radius(o)
    ]  # fmt: skip


def _radius(obj: ObjectSpec) -> float:
    """Radius of the circle around the footprint (m)."""
    return math.hypot(obj.size[0], obj.size[1]) / 2


def _at(obj: ObjectSpec, where: Placement) -> ObjectSpec:
    return ObjectSpec(obj.name, obj.shape, obj.size, obj.colour, (where.x, where.y), where.yaw,
                      obj.mass, obj.friction, obj.graspable)  # fmt: skip


# -- checking the parameters ---------------------------------------------------------------

_RANGES = ("cube_edge", "box_width", "box_aspect", "box_height", "stick_length", "stick_width",
           "cylinder_diameter", "cylinder_height", "density", "friction")  # fmt: skip


def _check_params(p: GeneratorParams) -> None:
    def fail(what: str) -> SceneError:
        return SceneError(f"random scene generator: {what}")

    if isinstance(p.max_sticks, bool) or not isinstance(p.max_sticks, int) or p.max_sticks < 0:
        raise fail(f"max_sticks must be an integer >= 0, got {p.max_sticks!r}")
    for name in ("min_objects", "max_objects"):
        value = getattr(p, name)
        if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= len(PALETTE):
            raise fail(f"{name} must be an integer 1..{len(PALETTE)}, got {value!r}")
    if p.min_objects > p.max_objects:
        raise fail(f"min_objects ({p.min_objects}) exceeds max_objects ({p.max_objects})")
    if not p.kinds or any(k not in KINDS for k in p.kinds) or isinstance(p.kinds, str):
        raise fail(f"kinds must be a non-empty tuple of {', '.join(KINDS)}, got {p.kinds!r}")
    for name in _RANGES:
        value = getattr(p, name)
        ok = isinstance(value, tuple) and len(value) == 2 and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0
            for v in value
        ) and value[0] <= value[1]  # fmt: skip
        if not ok:
            raise fail(f"{name} must be (low, high) with 0 < low <= high, got {value!r}")
    for name in ("max_slenderness", "min_gap", "table_margin"):
        value = getattr(p, name)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
            math.isfinite(value) and value >= 0
        ):
            raise fail(f"{name} must be a number >= 0, got {value!r}")
    _check_graspable(p, fail)


def _check_graspable(p: GeneratorParams, fail) -> None:
    narrow = {"cube_edge": p.cube_edge, "box_width": p.box_width, "stick_width": p.stick_width,
              "cylinder_diameter": p.cylinder_diameter}  # fmt: skip
    for name, (low, high) in narrow.items():
        if low < MIN_GRASP_WIDTH or high > MAX_GRASP_WIDTH:
            raise fail(
                f"{name} {low}..{high} m does not fit the gripper "
                f"({MIN_GRASP_WIDTH}..{MAX_GRASP_WIDTH} m)"
            )
    if p.box_aspect[0] < 1.0:
        raise fail(f"box_aspect must be >= 1 (long / narrow side), got {p.box_aspect!r}")

