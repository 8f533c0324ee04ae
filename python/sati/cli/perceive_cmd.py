"""``sati perceive FILE.pcd``: the table and the objects of a recorded organized cloud."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from typing import Any

import numpy as np

from sati.core import CoreProcess
from sati.core.perception_api import Segmentation
from sati.perception.pcd import PcdError, read_pcd
from sati.protocol.schema import load_schema


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("perceive", help="find the table and the objects in an organized PCD file")
    parser.add_argument("file", help="organized PCD file (ascii, binary or binary_compressed)")
    parser.add_argument("--json", action="store_true", help="print exactly the segment op's result as JSON")
    parser.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                        help="a segment parameter (repeatable), e.g. --param plane_decimation=2")
    parser.add_argument("--show", action="store_true", help="show the cloud, hull and boxes in meshcat until Ctrl+C")
    parser.set_defaults(func=_run)


def parse_params(items: list[str]) -> dict[str, Any]:
    """``NAME=VALUE`` strings to a params map, typed by the schema.

    Raises:
        ValueError: an unknown name or a value of the wrong type; the message lists the names.
    """
    fields = load_schema().op("segment").request["params"]["fields"]
    params: dict[str, Any] = {}
    for item in items:
        name, sep, text = item.partition("=")
        if not sep:
            raise ValueError(f"--param {item!r} is not NAME=VALUE")
        spec = fields.get(name)
        if spec is None:
            raise ValueError(f"unknown parameter {name!r}; known: {', '.join(sorted(fields))}")
        kind = spec["type"]
        try:
            if kind == "int":
                params[name] = int(text)
            elif kind == "float":
                params[name] = float(text)
            elif kind == "bool":
                if text.lower() not in ("true", "false", "1", "0", "yes", "no"):
                    raise ValueError(text)
                params[name] = text.lower() in ("true", "1", "yes")
            else:
                params[name] = text
        except ValueError:
            raise ValueError(f"--param {name} needs a {kind}, not {text!r}") from None
    return params


def summary(seg: Segmentation, path: str) -> str:
    """A readable report of a segment result."""
    t = seg.table
    lines = [
        f"{path}: table and {len(seg.objects)} object(s), poses in the {seg.frame} frame",
        (f"table: normal ({t.normal[0]:+.3f}, {t.normal[1]:+.3f}, {t.normal[2]:+.3f}), "
         f"centroid ({t.centroid[0]:.3f}, {t.centroid[1]:.3f}, {t.centroid[2]:.3f}) m, "
         f"{len(t.hull)} hull vertices, {t.inlier_count} inliers"),
    ]
    for o in seg.objects:
        colour = f", colour ({o.mean_color[0]:.0f}, {o.mean_color[1]:.0f}, {o.mean_color[2]:.0f})" if o.mean_color is not None else ""
        lines.append(
            f"object {o.id}: centre ({o.centroid[0]:.3f}, {o.centroid[1]:.3f}, {o.centroid[2]:.3f}) m, "
            f"size {o.size[0] * 100:.1f} x {o.size[1] * 100:.1f} x {o.size[2] * 100:.1f} cm, "
            f"{o.point_count} points{colour}"
        )
    stages = ", ".join(f"{k} {v:.1f}" for k, v in seg.timing_ms.items() if k != "total")
    lines.append(f"time in the core: {seg.timing_ms['total']:.1f} ms ({stages})")
    return "\n".join(lines)


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_jsonable(v) for v in value]
    if isinstance(value, (bytes, bytearray)):
        return np.frombuffer(value, dtype="<u4").tolist()  # the only bin of the result: indices
    return value


def _run(args: argparse.Namespace) -> int:
    try:
        params = parse_params(args.param)
        cloud = read_pcd(args.file)
    except (ValueError, PcdError, OSError) as e:
        print(f"sati perceive: {e}", file=sys.stderr)
        return 2
    with CoreProcess() as core:
        seg = core.segment(cloud.xyz, cloud.rgb, params=params)
    if args.json:
        json.dump(_jsonable(seg.raw), sys.stdout)
        sys.stdout.write("\n")
    else:
        print(summary(seg, args.file))
    if args.show:
        import meshcat

        from sati.perception.show import draw

        vis = meshcat.Visualizer()
        server = vis.window.server_proc  # the meshcat server subprocess this command owns
        try:
            draw(vis, cloud.xyz, cloud.rgb, seg)
            print(f"meshcat: {vis.url()} (Ctrl+C to quit)", file=sys.stderr, flush=True)
            while server.poll() is None:
                time.sleep(0.5)
        except KeyboardInterrupt:
            pass
        finally:
            if server.poll() is None:
                server.terminate()
                try:
                    server.wait(timeout=5.0)
                except subprocess.TimeoutExpired:
                    server.kill()
                    server.wait()
    return 0
