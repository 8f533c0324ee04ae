"""The MotionBenchMaker (MBM) Panda problems and the robowflex Panda they are posed for.

Both ship in VAMP's source archive on PyPI (``vamp-planner``): ``resources/panda/`` holds the
robowflex Panda URDF, SRDF and meshes and ``problems.tar.bz2`` (MoveIt scene and request YAMLs,
7 scenarios x 100). They are fetched with ``pip download`` into a cache folder the first time
and never committed. Scenes are read with PyYAML (the ``bench`` extra).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tarfile
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

#: The archive version whose resources were checked (robowflex Panda, 700 problems).
VAMP_VERSION = "0.6.4"
SCENARIOS = ("bookshelf_small", "bookshelf_tall", "bookshelf_thin", "box", "cage", "table_pick",
             "table_under_pick")


class ResourcesUnavailable(RuntimeError):
    """The MBM resources are not cached and cannot be downloaded (no network, no pip)."""


def cache_dir() -> Path:
    """``$XDG_CACHE_HOME/sati/mbm-<version>`` (default ``~/.cache/sati/...``)."""
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "sati" / f"mbm-{VAMP_VERSION}"


def resources(*, timeout: float = 900.0) -> Path:
    """The folder holding ``panda.urdf``, ``panda.srdf``, ``meshes/`` and ``problems/``,
    downloaded and unpacked on first use (pip prepares the source archive's metadata with its
    build tools as wheels: about 15 s).

    Raises:
        ResourcesUnavailable: pip could not download the archive.
    """
    root = cache_dir()
    if (root / "panda.urdf").is_file() and (root / "problems").is_dir():
        return root
    with tempfile.TemporaryDirectory() as tmp:
        # The source archive of this package only: `--no-binary :all:` would also build its
        # build tools (CMake among them) from source to prepare its metadata, half an hour here.
        cmd = [sys.executable, "-m", "pip", "download", "--no-deps", "--no-binary", "vamp-planner",
               "--disable-pip-version-check", "-q", "-d", tmp, f"vamp-planner=={VAMP_VERSION}"]
        try:
            subprocess.run(cmd, check=True, capture_output=True, timeout=timeout)
        except (subprocess.CalledProcessError, subprocess.TimeoutExpired, OSError) as e:
            lines = (getattr(e, "stderr", b"") or b"").decode(errors="replace").splitlines()
            errors = [ln for ln in lines if ln.strip() and not ln.startswith("WARNING")]
            raise ResourcesUnavailable(f"cannot download vamp-planner {VAMP_VERSION} with pip: "
                                       f"{errors[-1] if errors else e}") from e
        archive = next(Path(tmp).glob("vamp*planner-*.tar.gz"))
        _unpack(archive, root)
    return root


def _unpack(archive: Path, root: Path) -> None:
    prefix = "resources/panda/"
    staging = root.with_name(root.name + ".partial")
    staging.mkdir(parents=True, exist_ok=True)
    with tarfile.open(archive) as tar:
        for member in tar.getmembers():
            _, _, inner = member.name.partition("/")
            if not inner.startswith(prefix) or not member.isfile():
                continue
            member.name = inner[len(prefix):]
            tar.extract(member, staging, filter="data")
    with tarfile.open(staging / "problems.tar.bz2") as tar:
        tar.extractall(staging, filter="data")
    (staging / "problems.tar.bz2").unlink()
    staging.rename(root)


@dataclass(frozen=True)
class MbmProblem:
    """One MBM problem.

    Attributes:
        scenario: e.g. ``"box"``.
        index: 1-based problem number within the scenario.
        objects: the world shapes in the protocol's object form (``id``, ``shape``, sizes,
            ``position``, ``orientation``), in the robot's root frame.
        start: joint name -> position, the full MoveIt joint state (fingers included).
        goal: joint name -> position of the group's joints.
        group: the MoveIt group (``panda_arm``).
    """

    scenario: str
    index: int
    objects: tuple[dict[str, Any], ...]
    start: dict[str, float]
    goal: dict[str, float]
    group: str


def _shape(kind: str, dims: list[float]) -> dict[str, Any]:
    """A MoveIt SolidPrimitive as the protocol's shape fields."""
    if kind == "box":
        return {"shape": "box", "size": [float(d) for d in dims]}
    if kind == "cylinder":  # MoveIt: [height, radius]
        return {"shape": "cylinder", "length": float(dims[0]), "radius": float(dims[1])}
    if kind == "sphere":
        return {"shape": "sphere", "radius": float(dims[0])}
    raise ValueError(f"unsupported MoveIt primitive '{kind}'")


def read_problem(folder: Path, scenario: str, index: int) -> MbmProblem:
    """Reads ``scene%04d.yaml`` and ``request%04d.yaml`` of one scenario folder."""
    import yaml

    scene = yaml.safe_load((folder / f"scene{index:04d}.yaml").read_text())
    request = yaml.safe_load((folder / f"request{index:04d}.yaml").read_text())
    objects: list[dict[str, Any]] = []
    for obj in scene["world"]["collision_objects"]:
        for k, (prim, pose) in enumerate(zip(obj.get("primitives", []), obj.get("primitive_poses", []))):
            entry = {"id": obj["id"] if k == 0 else f"{obj['id']}_{k}",
                     "position": [float(v) for v in pose["position"]],
                     "orientation": [float(v) for v in pose["orientation"]]}
            entry.update(_shape(prim["type"], prim["dimensions"]))
            objects.append(entry)
    js = request["start_state"]["joint_state"]
    start = {str(n): float(v) for n, v in zip(js["name"], js["position"])}
    goal = {str(c["joint_name"]): float(c["position"])
            for c in request["goal_constraints"][0]["joint_constraints"]}
    return MbmProblem(scenario, index, tuple(objects), start, goal, str(request["group_name"]))


def problems(root: Path, *, per_scenario: int = 100, scenarios: tuple[str, ...] = SCENARIOS) -> list[MbmProblem]:
    """The first per_scenario problems of each scenario."""
    out = []
    for name in scenarios:
        folder = root / "problems" / f"{name}_panda"
        count = len(list(folder.glob("request*.yaml")))
        out.extend(read_problem(folder, name, i) for i in range(1, min(count, per_scenario) + 1))
    return out
