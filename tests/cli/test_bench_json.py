"""``sati bench NAME --json`` prints JSON only, whatever the benchmark's libraries print."""

from __future__ import annotations

import json
import subprocess
import sys

# A benchmark module whose run writes to file descriptor 1 behind Python's back, as pybullet's
# C code does with its mesh warnings, then returns its result.
_SCRIPT = """
import argparse, os, types
from sati.cli import bench_cmd
module = types.SimpleNamespace(run=lambda args: (os.write(1, b"b3Warning: not found\\\\n"), {"ok": 1})[1])
raise SystemExit(bench_cmd.make_runner(module)(argparse.Namespace(json=True)))
"""


def test_json_output_survives_c_level_prints() -> None:
    out = subprocess.run([sys.executable, "-c", _SCRIPT], capture_output=True, text=True, timeout=60, check=False)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout) == {"ok": 1}
    assert "b3Warning" in out.stderr  # not lost: moved to stderr
