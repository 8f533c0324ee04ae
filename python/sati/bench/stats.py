"""Summary statistics shared by the benchmarks."""

from __future__ import annotations

import socket

import numpy as np


def summarize(samples_s: list[float]) -> dict[str, float]:
    """Median, p95, p99, min and max of durations given in seconds, reported in milliseconds."""
    a = np.asarray(samples_s, dtype=float) * 1e3
    return {
        "n": int(a.size),
        "median_ms": float(np.median(a)),
        "p95_ms": float(np.percentile(a, 95)),
        "p99_ms": float(np.percentile(a, 99)),
        "min_ms": float(a.min()),
        "max_ms": float(a.max()),
    }


def free_tcp_port() -> int:
    """A TCP port on 127.0.0.1 that is free right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])
