"""The schema, the core and the Python client name the same ops, fields and error codes."""

from __future__ import annotations

import subprocess
from pathlib import Path

from sati.core import Core, CoreProcess
from sati.protocol.schema import load_schema

REPO = Path(__file__).resolve().parents[2]


def test_every_schema_op_has_a_python_method_and_vice_versa() -> None:
    schema_ops = set(load_schema().ops)
    for cls in (Core, CoreProcess):
        missing = sorted(op for op in schema_ops if not callable(getattr(cls, op, None)))
        assert not missing, f"{cls.__name__} has no method for ops {missing}"
    api_methods = set()
    from sati.core import perception_api, planning_api, service_api

    for module, name in ((service_api, "ServiceApi"), (perception_api, "PerceptionApi"), (planning_api, "PlanningApi")):
        cls = getattr(module, name)
        api_methods |= {m for m, v in vars(cls).items() if callable(v) and not m.startswith("_")}
    assert api_methods - schema_ops == set(), f"Python wraps ops the schema does not define: {api_methods - schema_ops}"


def test_core_binary_serves_exactly_the_schema_ops(core: CoreProcess) -> None:
    listed = subprocess.run([str(core.binary), "--list-ops"], capture_output=True, text=True, check=True, timeout=10)
    assert sorted(listed.stdout.split()) == sorted(load_schema().ops)


def test_every_error_code_an_op_declares_is_defined() -> None:
    schema = load_schema()
    for op in schema.ops.values():
        undefined = set(op.errors) - set(schema.errors)
        assert not undefined, f"op {op.name} declares undefined error codes {undefined}"


def test_protocol_doc_is_current() -> None:
    """docs/protocol.md is rendered from the schema by scripts/render_protocol_doc.py."""
    import runpy

    render = runpy.run_path(str(REPO / "scripts" / "render_protocol_doc.py"))["render"]
    assert (REPO / "docs" / "protocol.md").read_text() == render(load_schema()), (
        "docs/protocol.md is stale: run `make docs`"
    )
