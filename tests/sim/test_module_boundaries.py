"""The simulation's modules talk through public members only, and the trajectory run and the
stepper do not import the facade (the old execution <-> simulation import circle)."""

from __future__ import annotations

import ast
from pathlib import Path

import sati.sim

SIM_DIR = Path(sati.sim.__file__).parent


def _tree(name: str) -> ast.Module:
    return ast.parse((SIM_DIR / name).read_text(encoding="utf-8"))


def test_no_module_of_the_simulation_uses_another_objects_private_members():
    found = []
    for path in sorted(SIM_DIR.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if not isinstance(node, ast.Attribute):
                continue
            private = node.attr.startswith("_") and not node.attr.startswith("__")
            own = isinstance(node.value, ast.Name) and node.value.id in ("self", "cls")
            if private and not own:
                found.append(f"{path.name}:{node.lineno}: .{node.attr}")
    assert found == []


def test_the_trajectory_run_and_the_stepper_do_not_import_the_simulation():
    for name in ("execution.py", "stepper.py"):
        imported = set()
        for node in ast.walk(_tree(name)):
            if isinstance(node, ast.ImportFrom) and node.module:
                imported.add(node.module)
            elif isinstance(node, ast.Import):
                imported.update(a.name for a in node.names)
        assert "sati.sim.simulation" not in imported, name
        assert not any(m == "sati.sim" for m in imported), name  # the package re-exports it
