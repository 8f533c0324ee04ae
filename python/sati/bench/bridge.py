"""Round-trip latency of the Python <-> core bridge, beside a bare pyzmq <-> cppzmq echo.

For each transport (ipc, tcp loopback) it measures: ``ping`` with no payload; a 640x480
float32 XYZ cloud (3,686,400 bytes) sent and acknowledged; the same cloud sent and echoed
back. The floor is ``sati-bare-echo`` (cpp/apps/bare_echo_main.cc): a ROUTER that returns each
frame untouched, driven by a bare pyzmq DEALER with no msgpack, no validation, no dispatch.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import zmq

from sati.bench.stats import free_tcp_port, summarize
from sati.core import CoreProcess, find_core_binary
from sati.core.client import ZERO_COPY_MIN_BYTES

CLOUD_BYTES = 640 * 480 * 3 * 4


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--pings", type=int, default=2000, help="ping round trips per transport (default 2000)")
    parser.add_argument("--clouds", type=int, default=200, help="cloud round trips per transport (default 200)")


def _time(fn: Callable[[], object], n: int, warmup: int = 20) -> list[float]:
    for _ in range(warmup):
        fn()
    samples = []
    for _ in range(n):
        start = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - start)
    return samples


def _bare_echo(endpoint: str, pings: int, clouds: int) -> dict[str, Any]:
    binary = find_core_binary().parent / "sati-bare-echo"
    if not binary.is_file():
        raise FileNotFoundError(f"{binary} is missing: build it with `make build`")
    process = subprocess.Popen([str(binary), endpoint], stdin=subprocess.DEVNULL)
    context = zmq.Context.instance()
    socket = context.socket(zmq.DEALER)
    socket.setsockopt(zmq.LINGER, 0)
    socket.setsockopt(zmq.RCVTIMEO, 5000)
    socket.connect(endpoint)
    try:
        small = b"\x00" * 48  # about the size of an encoded ping request
        cloud = os.urandom(1024) * (CLOUD_BYTES // 1024)

        def echo(payload: bytes) -> Callable[[], object]:
            copy = len(payload) < ZERO_COPY_MIN_BYTES  # the same policy as sati.core's Transport

            def run() -> object:
                socket.send(payload, copy=copy)
                return socket.recv(copy=copy)

            return run

        return {
            "ping": summarize(_time(echo(small), pings)),
            "cloud_echo": summarize(_time(echo(cloud), clouds, warmup=5)),
        }
    finally:
        socket.close(linger=0)
        process.terminate()
        process.wait(timeout=5)


def _core(endpoint: str | None, pings: int, clouds: int) -> dict[str, Any]:
    cloud = os.urandom(1024) * (CLOUD_BYTES // 1024)
    with CoreProcess(endpoint=endpoint) as core:
        return {
            "ping": summarize(_time(core.ping, pings)),
            "cloud_ack": summarize(_time(lambda: core.ping(cloud), clouds, warmup=5)),
            "cloud_echo": summarize(_time(lambda: core.ping(cloud, echo=True), clouds, warmup=5)),
        }


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Runs the benchmark; returns per-transport figures for sati and the bare floor, and ratios."""
    result: dict[str, Any] = {"cloud_bytes": CLOUD_BYTES, "transports": {}}
    with tempfile.TemporaryDirectory(prefix="sati-bench-") as tmp:
        endpoints = {
            "ipc": (f"ipc://{Path(tmp) / 'core.sock'}", f"ipc://{Path(tmp) / 'echo.sock'}"),
            "tcp": (f"tcp://127.0.0.1:{free_tcp_port()}", f"tcp://127.0.0.1:{free_tcp_port()}"),
        }
        for name, (core_endpoint, echo_endpoint) in endpoints.items():
            sati = _core(core_endpoint, args.pings, args.clouds)
            bare = _bare_echo(echo_endpoint, args.pings, args.clouds)
            result["transports"][name] = {
                "sati": sati,
                "bare_echo": bare,
                "ratio_ping_median": sati["ping"]["median_ms"] / bare["ping"]["median_ms"],
                "ratio_cloud_ack_vs_bare_echo_median": sati["cloud_ack"]["median_ms"] / bare["cloud_echo"]["median_ms"],
                "ratio_cloud_echo_median": sati["cloud_echo"]["median_ms"] / bare["cloud_echo"]["median_ms"],
            }
    return result


def format(result: dict[str, Any]) -> str:
    """A readable table of the result."""
    lines = [f"{'transport':9} {'measure':11} {'sati med':>9} {'sati p99':>9} {'bare med':>9} {'ratio':>6}  (ms)"]
    for name, t in result["transports"].items():
        rows = [
            ("ping", t["sati"]["ping"], t["bare_echo"]["ping"]),
            ("cloud ack", t["sati"]["cloud_ack"], t["bare_echo"]["cloud_echo"]),
            ("cloud echo", t["sati"]["cloud_echo"], t["bare_echo"]["cloud_echo"]),
        ]
        for label, s, b in rows:
            lines.append(f"{name:9} {label:11} {s['median_ms']:9.3f} {s['p99_ms']:9.3f} {b['median_ms']:9.3f} "
                         f"{s['median_ms'] / b['median_ms']:6.2f}")
    return "\n".join(lines)
