"""``sati run``: the core, the simulation and the browser GUI (http://127.0.0.1:7000 by default)."""

from __future__ import annotations

import argparse
import os
import sys
import threading
import webbrowser

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 7000
#: Environment variable that fixes the access token (otherwise a fresh one per run).
TOKEN_ENV = "SATI_TOKEN"


def register(subparsers: argparse._SubParsersAction) -> None:
    run = subparsers.add_parser("run", help="start the simulation and the browser GUI")
    run.add_argument("--host", default=DEFAULT_HOST,
                     help=f"address to listen on (default {DEFAULT_HOST}); any other needs the printed token")
    run.add_argument("--port", type=int, default=DEFAULT_PORT, help=f"TCP port (default {DEFAULT_PORT})")
    run.add_argument("--scene", default="default", help="scene name or file (default: default)")
    run.add_argument("--seed", type=int, default=0, help="seed of the object placement (default 0)")
    run.add_argument("--no-browser", action="store_true", help="do not open a browser")
    run.add_argument("--core", default=None, metavar="ENDPOINT",
                     help="a running sati-core (e.g. tcp://core:5757); default: start a private one")
    run.add_argument("--fast", action="store_true", help="simulate as fast as possible, not in real time")
    run.add_argument("--cloud", metavar="FILE.pcd", default=None,
                     help="a recorded cloud: its perceived objects become the scene, as simulated twins on the table")
    run.add_argument("--sensor-pose", metavar="X,Y,Z,QX,QY,QZ,QW", default=None,
                     help="the recorded sensor's pose in the world (default: the cloud's table mapped onto the table)")
    run.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from sati.engine import Session
    from sati.gui import GuiParams, GuiServer
    from sati.gui.session_bridge import BridgeParams

    scene, core, recorded_cloud = args.scene, args.core, None
    if args.cloud is not None:
        try:
            scene, core, recorded_cloud = _cloud_scene(args)
        except Exception as e:  # noqa: BLE001 - any reason the cloud cannot be used is one line
            print(f"sati run: {args.cloud}: {e}", file=sys.stderr)
            return 2
    print(f"sati: starting the simulation ({getattr(scene, 'name', scene)}, seed {args.seed}) and the core…",
          flush=True)
    try:
        session = Session(scene=scene, headless=True, seed=args.seed, realtime=not args.fast, core=core)
    except Exception:
        if core is not args.core:
            core.close()
        raise
    try:
        params = GuiParams(host=args.host, port=args.port, token=os.environ.get(TOKEN_ENV) or None,
                           bridge=BridgeParams(scene=args.scene, recorded_cloud=recorded_cloud))
        server = GuiServer(session, params).start_in_thread()
        try:
            url = server.url
            print(f"sati: the GUI is at {url}", flush=True)
            if args.host in ("0.0.0.0", "::"):
                # One URL only: a hostname seen from here (a container's, say) may mean nothing
                # to the browser's machine, which knows best how it reaches this one.
                print("sati: listening on every address: from another machine, open that URL with "
                      "this machine's address in place of 127.0.0.1", flush=True)
            if not args.no_browser:
                webbrowser.open(url, new=2)
            print("sati: press Ctrl-C to stop", flush=True)
            threading.Event().wait()
        finally:
            server.shutdown()
    except KeyboardInterrupt:
        print("sati: stopping", file=sys.stderr)
    finally:
        session.close()
        if core is not args.core:
            core.close()
    return 0


def _cloud_scene(args: argparse.Namespace) -> tuple:
    """The scene of ``--cloud``, the core that perceived it (kept for the session) and the
    recorded cloud in the world, for the viewer."""
    from sati.core import Core, CoreProcess
    from sati.perception.recorded_scene import parse_sensor_pose, recorded_scene

    pose = parse_sensor_pose(args.sensor_pose)
    core = CoreProcess() if args.core is None else Core.connect(args.core)
    try:
        built = recorded_scene(core, args.cloud, sensor_pose=pose, base=args.scene)
    except Exception:
        core.close()
        raise
    names = ", ".join(f"{o.shape} {o.size[0] * 100:.0f} x {o.size[1] * 100:.0f} x {o.size[2] * 100:.0f} cm"
                      for o in built.scene.objects) or "no object"
    print(f"sati: {args.cloud}: {names} on the table", flush=True)
    return built.scene, core, built.world_cloud()
