"""The core never puts invalid UTF-8 in a reply: requests that carry malformed UTF-8 in field
names, op names, ids or strings get an error reply that the project's client decodes with
``raw=False`` (strict UTF-8), and the core keeps serving."""

from __future__ import annotations

from collections.abc import Iterator

import msgpack
import pytest
import zmq

from sati.core import CoreProcess

BAD = b"\xff\xfe\xc3("  # not UTF-8


@pytest.fixture(scope="module")
def socket() -> Iterator[zmq.Socket]:
    with CoreProcess() as core:
        ctx = zmq.Context.instance()
        s = ctx.socket(zmq.REQ)
        s.setsockopt(zmq.RCVTIMEO, 10000)
        s.setsockopt(zmq.SNDTIMEO, 10000)
        s.setsockopt(zmq.LINGER, 0)
        s.connect(core.endpoint)
        yield s
        s.close()


def _send(socket: zmq.Socket, frame: dict) -> dict:
    """Packs ``frame`` with byte keys and values as msgpack str (raw bytes, no UTF-8 check)."""
    socket.send(msgpack.packb(frame, use_bin_type=False))
    reply = socket.recv()
    return msgpack.unpackb(reply, raw=False)  # strict: raises on invalid UTF-8


@pytest.mark.parametrize("frame, code, says", [
    ({b"protocol": 1, b"id": 1, b"op": b"ping", b"ar" + BAD: {}}, "bad_request", "unknown request field"),
    ({b"protocol": 1, b"id": 1, b"op": b"pi" + BAD, b"args": {}}, "unknown_op", "unknown op"),
    ({b"protocol": 1, b"id": b"x" + BAD, b"op": b"ping", b"args": {}}, "bad_request", "UTF-8 str"),
    ({b"protocol": 1, b"id": 1, b"op": b"set_scene", b"args": {b"pad" + BAD: 0.0}}, "invalid_argument",
     "not valid UTF-8"),
    ({b"protocol": 1, b"id": 1, b"op": b"set_scene",
      b"args": {b"remove": [b"box" + BAD]}}, "invalid_argument", "not valid UTF-8"),
])
def test_malformed_utf8_gets_a_decodable_error_reply(socket: zmq.Socket, frame: dict, code: str, says: str) -> None:
    reply = _send(socket, frame)
    assert reply["ok"] is False
    assert reply["error"]["code"] == code, reply
    assert says in reply["error"]["message"], reply
    assert _send(socket, {b"protocol": 1, b"id": 2, b"op": b"ping", b"args": {}})["ok"] is True
