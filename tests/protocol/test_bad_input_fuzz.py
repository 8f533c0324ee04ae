"""2,000 malformed or random frames sent straight to the real core's socket: each gets an error
reply that names a known error code, and the core keeps serving throughout."""

from __future__ import annotations

import msgpack
import zmq
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sati.core import CoreProcess
from sati.protocol.schema import load_schema

SCHEMA = load_schema()

scalars = st.one_of(
    st.none(), st.booleans(), st.integers(min_value=-(2**63), max_value=2**64 - 1),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=20), st.binary(max_size=64),
)
values = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=6), st.dictionaries(st.text(max_size=8), inner, max_size=6)), max_leaves=20)
op_names = st.one_of(st.sampled_from(sorted(SCHEMA.ops) + ["", "PING", "segment ", "x" * 100]), st.text(max_size=12))
#: ops whose arguments are fuzzed: everything but shutdown, which a valid frame would honour
fuzzed_ops = st.sampled_from(sorted(set(SCHEMA.ops) - {"shutdown"}))


def envelope(op: object, args: object, protocol: object = 1, rid: object = 1) -> dict:
    return {"protocol": protocol, "id": rid, "op": op, "args": args}


frames = st.one_of(
    st.binary(max_size=256),  # raw bytes, mostly not msgpack
    values.map(lambda v: msgpack.packb(v, use_bin_type=True)),  # msgpack, mostly not a request
    st.builds(envelope, fuzzed_ops, st.dictionaries(st.text(max_size=10), values, max_size=5)).map(
        lambda f: msgpack.packb(f, use_bin_type=True)),  # right op, random arguments
    st.builds(envelope, op_names.filter(lambda o: o != "shutdown"), values, values, values).map(
        lambda f: msgpack.packb(f, use_bin_type=True)),  # random envelope fields
    st.just(b"\xdd\xff\xff\xff\xff"),  # array header claiming 4 billion elements
    st.just(b"\xc6\x7f\xff\xff\xff"),  # bin header claiming 2 GiB
)


class RawClient:
    def __init__(self, endpoint: str) -> None:
        self.socket = zmq.Context.instance().socket(zmq.DEALER)
        self.socket.setsockopt(zmq.LINGER, 0)
        self.socket.setsockopt(zmq.RCVTIMEO, 5000)
        self.socket.connect(endpoint)

    def call(self, frame: bytes) -> dict:
        self.socket.send(frame)
        return msgpack.unpackb(self.socket.recv(), raw=False)


def test_2000_random_frames_each_get_an_answer_and_the_core_survives(core: CoreProcess) -> None:
    client = RawClient(core.endpoint)
    pid = core.pid
    answered = {"ok": 0, "error": 0}

    @settings(max_examples=2000, deadline=None, derandomize=True,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
    @given(frames)
    def one(frame: bytes) -> None:
        reply = client.call(frame)
        assert isinstance(reply, dict) and set(reply) >= {"protocol", "id", "ok"}
        if reply["ok"]:
            answered["ok"] += 1
            assert "result" in reply
        else:
            answered["error"] += 1
            assert reply["error"]["code"] in SCHEMA.errors, reply
            assert isinstance(reply["error"]["message"], str) and reply["error"]["message"]

    one()
    assert answered["error"] + answered["ok"] >= 2000
    assert answered["error"] > 1500, answered
    assert core.pid == pid and core._process is not None and core._process.poll() is None, "the core died"
    assert core.ping()["payload_bytes"] == 0
    client.socket.close()


def test_specific_bad_inputs_name_the_field(core: CoreProcess) -> None:
    client = RawClient(core.endpoint)
    cases = [
        (msgpack.packb(envelope("ping", {"echo": 1.5})), "invalid_argument", "args.echo"),
        (msgpack.packb(envelope("ping", {"payload": float("nan")})), "invalid_argument", "args.payload"),
        (msgpack.packb(envelope("ping", {}, protocol=2)), "version_mismatch", "protocol 2"),
        (msgpack.packb([envelope("ping", {})]), "bad_request", "must be a map"),
        (b"\x81\xa2id", "malformed", "not valid msgpack"),
    ]
    for frame, code, part in cases:
        reply = client.call(frame)
        assert reply["ok"] is False
        assert reply["error"]["code"] == code, reply
        assert part in reply["error"]["message"], reply
    client.socket.close()
