"""The golden encodings under tests/golden, decoded with msgpack-python and the Python validator
(the ctest suite decodes the same files with the core's decoder)."""

from __future__ import annotations

import json
from pathlib import Path

import msgpack
import pytest

from sati.protocol.schema import load_schema
from sati.protocol.validate import ValidationError, validate_fields, validate_request_args

GOLDEN = Path(__file__).resolve().parent.parent / "golden"
INDEX = json.loads((GOLDEN / "index.json").read_text())


def python_verdict(data: bytes) -> tuple[str, str]:
    """The verdict of the Python side, with the rules the core applies (envelope, then args)."""
    schema = load_schema()
    try:
        frame = msgpack.unpackb(data, raw=False)
    except Exception as e:  # noqa: BLE001 -- msgpack raises several types for bad input
        return "malformed", f"message is not valid msgpack: {e}"
    if not isinstance(frame, dict):
        return "bad_request", "request must be a map"
    for name in ("id", "protocol", "op"):
        if name not in frame:
            return "bad_request", f"field '{name}' is required"
    if not isinstance(frame["op"], str):
        return "bad_request", "field 'op' must be a str"
    if frame["protocol"] != schema.protocol_version:
        return "version_mismatch", f"client speaks protocol {frame['protocol']}"
    if frame["op"] not in schema.ops:
        return "unknown_op", f"unknown op '{frame['op']}'"
    extra = set(frame) - {"id", "protocol", "op", "args"}
    if extra:
        return "bad_request", f"unknown request field '{min(extra)}'"
    try:
        validate_request_args(schema, frame["op"], frame.get("args", {}))
    except ValidationError as e:
        return "invalid_argument", str(e)
    return "ok", ""


@pytest.mark.parametrize("entry", INDEX["requests"], ids=lambda e: e["file"])
def test_golden_request_verdicts_match(entry: dict) -> None:
    code, message = python_verdict((GOLDEN / entry["file"]).read_bytes())
    assert code == entry["expect"], message
    if "message_contains" in entry and entry["expect"] != "malformed":
        assert entry["message_contains"] in message


@pytest.mark.parametrize("entry", INDEX["replies"], ids=lambda e: e["file"])
def test_golden_replies_match_the_reply_envelope(entry: dict) -> None:
    schema = load_schema()
    reply = msgpack.unpackb((GOLDEN / entry["file"]).read_bytes(), raw=False)
    validate_fields(schema.reply_envelope, reply, "reply", schema.limits)
    assert reply["ok"] is entry["ok"]
    if not reply["ok"]:
        assert reply["error"]["code"] == entry["code"]
        assert reply["error"]["code"] in schema.errors


def test_golden_files_are_current(tmp_path: Path) -> None:
    """scripts/make_golden.py reproduces the committed files byte for byte."""
    import runpy

    module = runpy.run_path(str(GOLDEN.parent.parent / "scripts" / "make_golden.py"))
    for name, frame, *_ in module["REQUESTS"]:
        data = frame if isinstance(frame, bytes) else msgpack.packb(frame, use_bin_type=True)
        assert (GOLDEN / f"{name}.msgpack").read_bytes() == data, f"{name}.msgpack is stale: rerun make_golden.py"


def test_golden_replies_from_the_real_core_match(core) -> None:
    """A live ping reply has exactly the fields the schema documents for it."""
    schema = load_schema()
    result = core.ping()
    validate_fields(schema.op("ping").result, result, "result", schema.limits)
