#!/usr/bin/env python3
"""Writes the golden msgpack encodings under tests/golden/ and their verdicts in index.json.

Both test suites decode these files: the ctest suite with the core's decoder and validator,
the pytest suite with msgpack-python and sati.protocol.validate. Re-run after a schema change:
    .venv/bin/python scripts/make_golden.py
"""

from __future__ import annotations

import json
from pathlib import Path

import msgpack

GOLDEN = Path(__file__).resolve().parent.parent / "tests" / "golden"


def request(op: object, args: object = None, *, rid: object = 1, protocol: object = 1) -> dict:
    frame: dict = {"protocol": protocol, "id": rid, "op": op}
    if args is not None:
        frame["args"] = args
    return frame


# name -> (frame or raw bytes, expected verdict, substring of the error message)
REQUESTS: list[tuple[str, object, str, str | None]] = [
    ("hello", request("hello"), "ok", None),
    ("ping", request("ping", {}), "ok", None),
    ("ping_payload", request("ping", {"payload": b"\x00\x01\x02\x03", "echo": True}, rid="r-7"), "ok", None),
    ("shutdown", request("shutdown"), "ok", None),
    ("not_msgpack", b"\xc1\xc1", "malformed", "not valid msgpack"),
    ("truncated", msgpack.packb(request("ping"))[:-2], "malformed", "not valid msgpack"),
    ("trailing_bytes", msgpack.packb(request("ping")) + b"\x00", "malformed", "trailing bytes"),
    ("not_a_map", [1, 2, 3], "bad_request", "must be a map"),
    ("missing_id", {"protocol": 1, "op": "ping"}, "bad_request", "'id' is required"),
    ("missing_op", {"protocol": 1, "id": 3}, "bad_request", "'op' is required"),
    ("op_not_str", request(17), "bad_request", "'op' must be a str"),
    ("unknown_field", {**request("ping"), "extra": 1}, "bad_request", "unknown request field 'extra'"),
    ("wrong_version", request("ping", protocol=99), "version_mismatch", "protocol 99"),
    ("unknown_op", request("teleport"), "unknown_op", "unknown op 'teleport'"),
    ("wrong_type", request("ping", {"echo": "yes"}), "invalid_argument", "field 'args.echo' must be a bool"),
    ("unknown_arg", request("ping", {"colour": "red"}), "invalid_argument", "field 'args.colour' is not a known field"),
    ("args_not_map", request("ping", [1]), "invalid_argument", "field 'args' must be a map"),
    ("payload_not_bin", request("ping", {"payload": "text"}), "invalid_argument", "args.payload' must be bin"),
]

REPLIES: list[tuple[str, dict]] = [
    ("reply_ping", {"protocol": 1, "id": 1, "ok": True, "result": {"core_time_ns": 12345, "payload_bytes": 0}}),
    (
        "reply_error",
        {"protocol": 1, "id": 2, "ok": False, "error": {"code": "unknown_op", "message": "unknown op 'teleport'"}},
    ),
]


def main() -> None:
    GOLDEN.mkdir(parents=True, exist_ok=True)
    index: dict = {"requests": [], "replies": []}
    for name, frame, expect, message in REQUESTS:
        data = frame if isinstance(frame, bytes) else msgpack.packb(frame, use_bin_type=True)
        (GOLDEN / f"{name}.msgpack").write_bytes(data)
        entry = {"file": f"{name}.msgpack", "expect": expect}
        if message:
            entry["message_contains"] = message
        if expect == "ok":
            entry["op"] = frame["op"]  # type: ignore[index]
        index["requests"].append(entry)
    for name, frame in REPLIES:
        (GOLDEN / f"{name}.msgpack").write_bytes(msgpack.packb(frame, use_bin_type=True))
        entry = {"file": f"{name}.msgpack", "ok": frame["ok"]}
        if not frame["ok"]:
            entry["code"] = frame["error"]["code"]
        index["replies"].append(entry)
    (GOLDEN / "index.json").write_text(json.dumps(index, indent=2) + "\n")
    print(f"wrote {len(REQUESTS) + len(REPLIES)} golden encodings to {GOLDEN}")


if __name__ == "__main__":
    main()
