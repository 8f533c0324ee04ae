"""Validation of decoded msgpack values against the schema's field specs.

The rules are those of the core's validator (cpp/include/sati/protocol/validator.h), and the
messages read the same, so a client can refuse bad arguments before sending them and tests can
check both sides on the same golden encodings.
"""

from __future__ import annotations

import math
from typing import Any

from sati.protocol.schema import Schema


class ValidationError(ValueError):
    """A value does not match its field spec. ``code`` is always ``"invalid_argument"``."""

    code = "invalid_argument"


def _type_name(value: Any) -> str:
    if value is None:
        return "nil"
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, int):
        return "int"
    if isinstance(value, float):
        return "float"
    if isinstance(value, str):
        return "str"
    if isinstance(value, (bytes, bytearray, memoryview)):
        return "bin"
    if isinstance(value, (list, tuple)):
        return "array"
    if isinstance(value, dict):
        return "map"
    return type(value).__name__


def _fail(path: str, what: str) -> None:
    raise ValidationError(f"field '{path}' {what}")


def _fail_type(path: str, expected: str, value: Any) -> None:
    _fail(path, f"must be {expected}, got {_type_name(value)}")


def _check_range(spec: dict[str, Any], x: float, path: str) -> None:
    if "min" in spec and x < spec["min"]:
        _fail(path, f"must be >= {spec['min']}, got {x}")
    if "max" in spec and x > spec["max"]:
        _fail(path, f"must be <= {spec['max']}, got {x}")


def validate_value(spec: dict[str, Any], value: Any, path: str, limits: dict[str, int], depth: int = 0) -> None:
    """Checks ``value`` against ``spec``; raises ValidationError naming ``path``."""
    if depth > limits["max_depth"]:
        _fail(path, "is nested too deeply")
    kind = spec.get("type", "any")
    if kind == "any":
        return
    if kind == "bool":
        if not isinstance(value, bool):
            _fail_type(path, "a bool", value)
    elif kind == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            _fail_type(path, "an int", value)
        _check_range(spec, value, path)
    elif kind == "float":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            _fail_type(path, "a number", value)
        if not math.isfinite(value) and not spec.get("allow_nonfinite", False):
            _fail(path, f"must be finite, got {value}")
        _check_range(spec, value, path)
    elif kind == "str":
        if not isinstance(value, str):
            _fail_type(path, "a str", value)
        if len(value.encode()) > spec.get("max_len", limits["default_max_str_len"]):
            _fail(path, f"is too long: {len(value.encode())} bytes")
        if "enum" in spec and value not in spec["enum"]:
            _fail(path, f"must be one of {spec['enum']}, got {value!r}")
    elif kind == "bin":
        if not isinstance(value, (bytes, bytearray, memoryview)):
            _fail_type(path, "bin (bytes)", value)
        if "max_bytes" in spec and len(value) > spec["max_bytes"]:
            _fail(path, f"is too large: {len(value)} bytes")
    elif kind == "array":
        _validate_array(spec, value, path, limits, depth)
    elif kind == "map":
        if not isinstance(value, dict):
            _fail_type(path, "a map", value)
        if "fields" in spec:
            validate_fields(spec["fields"], value, path, limits, depth)
        elif "values" in spec:
            for key, item in value.items():
                if not isinstance(key, str):
                    _fail(path, "has a key that is not a string")
                validate_value(spec["values"], item, f"{path}.{key}", limits, depth + 1)
    else:
        raise ValueError(f"protocol schema: unknown type {kind!r} for {path}")


def _validate_array(spec: dict[str, Any], value: Any, path: str, limits: dict[str, int], depth: int) -> None:
    if not isinstance(value, (list, tuple)):
        _fail_type(path, "an array", value)
    n = len(value)
    if "len" in spec and n != spec["len"]:
        _fail(path, f"must have exactly {spec['len']} elements, got {n}")
    max_len = spec.get("max_len", limits["default_max_array_len"])
    if n > max_len:
        _fail(path, f"is too large: {n} elements, at most {max_len}")
    if "min_len" in spec and n < spec["min_len"]:
        _fail(path, f"must have at least {spec['min_len']} elements, got {n}")
    if "items" in spec:
        for i, item in enumerate(value):
            validate_value(spec["items"], item, f"{path}[{i}]", limits, depth + 1)


def validate_fields(fields: dict[str, Any], value: Any, path: str, limits: dict[str, int], depth: int = 0) -> None:
    """Checks a map against named field specs: required present, no unknown key, each valid."""
    if not isinstance(value, dict):
        _fail_type(path, "a map", value)
    for key, item in value.items():
        if not isinstance(key, str):
            _fail(path, f"has a key that is not a string ({_type_name(key)})")
        if key not in fields:
            _fail(f"{path}.{key}", "is not a known field")
        spec = fields[key]
        if item is None and not spec.get("required", True):
            continue
        validate_value(spec, item, f"{path}.{key}", limits, depth + 1)
    for name, spec in fields.items():
        if spec.get("required", True) and name not in value:
            _fail(f"{path}.{name}", "is required")


def validate_request_args(schema: Schema, op: str, args: dict[str, Any]) -> None:
    """Checks the arguments of ``op`` against the schema; raises ValidationError."""
    validate_fields(schema.op(op).request, args, "args", schema.limits)
