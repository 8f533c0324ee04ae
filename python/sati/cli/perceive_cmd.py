"""``sati perceive FILE.pcd ...``: the support plane and the objects of recorded clouds, one frame
after another with object ids kept across frames; a picture (``--png``) or a 3D view (``--show``)."""

from __future__ import annotations

import argparse
import json
import math
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from sati.core import CoreProcess
from sati.core.perception_api import Segmentation
from sati.errors import CoreError
from sati.perception.pcd import read_pcd
from sati.perception.picture import draw_picture
from sati.perception.table_frame import table_frame, to_table
from sati.perception.tracking import Track, Tracker
from sati.perception.viewpoint import viewpoint_up
from sati.protocol.schema import load_schema


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("perceive", help="find the support plane and the objects in PCD files")
    parser.add_argument("files", nargs="+", metavar="FILE",
                        help="PCD files (ascii, binary or binary_compressed; organized or HEIGHT 1), or folders "
                             "of them (their .pcd files in name order): several make a sequence")
    parser.add_argument("--json", action="store_true",
                        help="print one JSON line per frame: the segment op's result plus file and track_id per object")
    parser.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                        help="a segment parameter (repeatable), e.g. --param plane_decimation=2")
    parser.add_argument("--up", metavar="X,Y,Z", help="up in the sensor frame (default: from the PCD VIEWPOINT "
                        "when it says more than PCL's optical flip, else the optical convention -y)")
    parser.add_argument("--png", metavar="OUT.png", help="write a picture: the camera image with the boxes and "
                        "the table hull, beside a top-down view (a sequence adds _0001, _0002, ... to the name)")
    parser.add_argument("--show", action="store_true",
                        help="show the (last) cloud, hull and boxes in meshcat, table frame, until Ctrl+C")
    parser.set_defaults(func=_run)


def parse_up(text: str | None) -> list[float] | None:
    """``--up X,Y,Z`` to three floats (any non-zero length). Raises ValueError with a reason."""
    if text is None:
        return None
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise ValueError(f"--up needs three numbers X,Y,Z, not {text!r}") from None
    if len(values) != 3 or not all(math.isfinite(v) for v in values) or not any(values):
        raise ValueError(f"--up needs three finite numbers X,Y,Z, not all zero, not {text!r}")
    return values


def expand_inputs(paths: list[str]) -> list[Path]:
    """The files to read, in order: each file as given, each folder's ``*.pcd`` by name.

    Raises:
        ValueError: a path does not exist, or a folder holds no .pcd file.
    """
    out: list[Path] = []
    for text in paths:
        path = Path(text)
        if path.is_dir():
            found = sorted(p for p in path.iterdir() if p.suffix.lower() == ".pcd" and p.is_file())
            if not found:
                raise ValueError(f"{text}: the folder holds no .pcd file")
            out.extend(found)
        else:
            out.append(path)  # a missing file is reported when it is read
    return out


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


def summary(seg: Segmentation, path: str, ids: list[str]) -> str:
    """A readable report of a segment result; ids name the objects (tracked over a sequence)."""
    t = seg.table
    lines = [
        f"{path}: support plane and {len(seg.objects)} object(s), poses in the {seg.frame} frame ({seg.method} cloud)",
        (f"table: normal ({t.normal[0]:+.3f}, {t.normal[1]:+.3f}, {t.normal[2]:+.3f}), "
         f"{math.degrees(t.angle_to_up):.1f} deg from up ({seg.up_source}), confidence {t.confidence:.2f}, "
         f"centroid ({t.centroid[0]:.3f}, {t.centroid[1]:.3f}, {t.centroid[2]:.3f}) m, "
         f"{len(t.hull)} hull vertices, {t.inlier_count} inliers"),
    ]
    for o, name in zip(seg.objects, ids):
        colour = f", colour ({o.mean_color[0]:.0f}, {o.mean_color[1]:.0f}, {o.mean_color[2]:.0f})" if o.mean_color is not None else ""
        lines.append(
            f"{name}: centre ({o.centroid[0]:.3f}, {o.centroid[1]:.3f}, {o.centroid[2]:.3f}) m, "
            f"size {o.size[0] * 100:.1f} x {o.size[1] * 100:.1f} x {o.size[2] * 100:.1f} cm, "
            f"{o.point_count} points{colour}"
        )
    stages = ", ".join(f"{k} {v:.1f}" for k, v in seg.timing_ms.items() if k != "total")
    lines.append(f"time in the core: {seg.timing_ms['total']:.1f} ms ({stages})")
    return "\n".join(lines)


def tracks(seg: Segmentation) -> list[Track]:
    """The objects as matching sees them: positions in the table frame, colours 0..1."""
    frame = table_frame(seg)
    out = []
    for o in seg.objects:
        p = to_table(np.asarray(o.centroid).reshape(1, 3), frame)[0]
        colour = np.asarray(o.mean_color if o.mean_color is not None else (128, 128, 128), dtype=float) / 255.0
        out.append(Track(position=tuple(p), size=tuple(float(v) for v in o.size), color=tuple(colour)))
    return out


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_jsonable(v) for v in value]
    if isinstance(value, (bytes, bytearray)):
        return np.frombuffer(value, dtype="<u4").tolist()  # the only bin of the result: indices
    return value


class _Terminated(Exception):
    """SIGTERM arrived: unwind so that every child (core, meshcat server) is stopped."""


def _on_sigterm(_signum: int, _frame: Any) -> None:
    raise _Terminated()


def _png_path(base: str, index: int, count: int) -> Path:
    path = Path(base)
    return path if count == 1 else path.with_name(f"{path.stem}_{index + 1:04d}{path.suffix or '.png'}")


def _fail(path: Any, message: str) -> None:
    print(f"sati perceive: {path}: {message}" if path else f"sati perceive: {message}", file=sys.stderr)


def _frame(core: CoreProcess, path: Path, args: argparse.Namespace, params: dict[str, Any], up: list[float] | None,
           tracker: Tracker) -> tuple[int, Any]:
    """Reads, segments and reports one file; returns (exit code, (cloud, seg, ids) or None)."""
    try:
        cloud = read_pcd(path)
    except (ValueError, OSError) as e:  # PcdError and LzfError are ValueErrors
        _fail(path, str(e))
        return 2, None
    frame_up = up if up is not None else viewpoint_up(cloud.viewpoint)
    try:
        seg = core.segment(cloud.xyz, cloud.rgb, params=params, up=frame_up)
    except CoreError as e:
        if e.code != "no_table":
            _fail(path, f"{e.code}: {e.message}")
            return 2, None
        if args.json:
            print(json.dumps({"file": str(path), "status": "no_table", "message": e.message}), flush=True)
        else:
            print(f"{path}: no table: {e.message}", flush=True)
        return 1, None
    except ValueError as e:  # the client's schema check (sizes out of range, ...)
        _fail(path, str(e))
        return 2, None
    ids = tracker.update(tracks(seg))
    if args.json:
        raw = _jsonable(seg.raw)
        for obj, name in zip(raw["objects"], ids):
            obj["track_id"] = name
        print(json.dumps({"file": str(path), "status": "ok", **raw}), flush=True)
    else:
        print(summary(seg, str(path), ids), flush=True)
    return 0, (cloud, seg, ids)


def _run(args: argparse.Namespace) -> int:
    previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        return _run_frames(args)
    except _Terminated:
        return 143
    except KeyboardInterrupt:
        return 130
    finally:
        signal.signal(signal.SIGTERM, previous)


def _run_frames(args: argparse.Namespace) -> int:
    try:
        params = parse_params(args.param)
        up = parse_up(args.up)
        paths = expand_inputs(args.files)
    except ValueError as e:
        _fail(None, str(e))
        return 2
    tracker, status, last = Tracker(), 0, None
    with CoreProcess() as core:
        for index, path in enumerate(paths):
            code, shown = _frame(core, path, args, params, up, tracker)
            status = max(status, code)
            if shown is None:
                continue
            last = shown
            if args.png:
                cloud, seg, ids = shown
                try:
                    draw_picture(_png_path(args.png, index, len(paths)), cloud.xyz, cloud.rgb, seg, ids)
                except (OSError, ValueError) as e:
                    _fail(args.png, f"cannot write the picture: {e}")
                    status = 2
    if args.show and last is not None:
        _show(*last)
    return status


def _show(cloud: Any, seg: Segmentation, ids: list[str]) -> None:
    """Serves the scene in meshcat, in the table frame, until Ctrl+C or SIGTERM; the meshcat
    server this command started is stopped on every way out."""
    import meshcat

    from sati.perception.show import draw

    vis = meshcat.Visualizer()
    server = vis.window.server_proc  # the meshcat server subprocess this command owns
    try:
        draw(vis, cloud.xyz, cloud.rgb, seg, frame=np.linalg.inv(table_frame(seg)), labels=ids)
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
