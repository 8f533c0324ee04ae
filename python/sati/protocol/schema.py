"""The protocol schema, read from the JSON files beside this module.

``protocol.json`` holds the envelope, limits and error codes; ``ops/<module>.json`` the ops of
each core module. The C++ core embeds the very same files at build time, so both sides agree by
construction; tests check that each side serves and wraps exactly the schema's ops.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

SCHEMA_DIR = Path(__file__).resolve().parent


@dataclass(frozen=True)
class OpSpec:
    """One op: its module, docs, request and result field specs, and op-specific error codes."""

    name: str
    module: str
    doc: str
    request: dict[str, Any]
    result: dict[str, Any]
    errors: tuple[str, ...] = ()


@dataclass(frozen=True)
class Schema:
    """The whole protocol: version, envelope, limits, error codes and ops."""

    protocol_version: int
    doc: str
    request_envelope: dict[str, Any]
    reply_envelope: dict[str, Any]
    limits: dict[str, int]
    errors: dict[str, str]
    ops: dict[str, OpSpec] = field(default_factory=dict)

    def op(self, name: str) -> OpSpec:
        """The op called ``name``. Raises KeyError naming it when there is none."""
        try:
            return self.ops[name]
        except KeyError:
            raise KeyError(f"the protocol schema has no op {name!r}") from None


def parse_schema(directory: Path) -> Schema:
    """Reads ``protocol.json`` and ``ops/*.json`` from ``directory``.

    Raises:
        ValueError: a file is not valid JSON or an op is defined twice.
    """

    def load(path: Path) -> dict[str, Any]:
        try:
            return json.loads(path.read_text())
        except json.JSONDecodeError as e:
            raise ValueError(f"protocol schema file {path.name} is not valid JSON: {e}") from e

    top = load(directory / "protocol.json")
    ops: dict[str, OpSpec] = {}
    for path in sorted((directory / "ops").glob("*.json")):
        doc = load(path)
        for name, spec in doc["ops"].items():
            if name in ops:
                raise ValueError(f"protocol schema: op {name!r} is defined twice (again in {path.name})")
            ops[name] = OpSpec(
                name=name,
                module=doc["module"],
                doc=spec.get("doc", ""),
                request=spec.get("request", {}),
                result=spec.get("result", {}),
                errors=tuple(spec.get("errors", ())),
            )
    return Schema(
        protocol_version=top["protocol_version"],
        doc=top.get("doc", ""),
        request_envelope=top["request"],
        reply_envelope=top["reply"],
        limits=top["limits"],
        errors=top["errors"],
        ops=ops,
    )


@lru_cache(maxsize=1)
def load_schema() -> Schema:
    """The schema shipped with this package (parsed once)."""
    return parse_schema(SCHEMA_DIR)
