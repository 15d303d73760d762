"""``dynmanip explore``: serve the interactive explorer on this machine."""

from __future__ import annotations

import argparse
import importlib.util
import logging
import os
import signal
import socket
import sys
import threading
from pathlib import Path

from .._validation import check_joint_vector
from ..analysis._kernel import compiled_policy
from ._common import (
    CLIError,
    add_robot_arguments,
    count_arg,
    option_names,
    robot_from_args,
    vector_arg,
)

__all__ = ["register", "run"]

INSTALL_HINT = (
    "the explorer needs viser; install the optional extra: pip install 'dynmanip[explore]'"
)

DEFAULT_HOST = "127.0.0.1"


def register(sub) -> None:
    parser = sub.add_parser(
        "explore",
        help="interactive explorer in the browser: drag the joints, watch the polytope move",
        description=(
            "Serve a page on this machine with a slider per joint position and velocity, the "
            "arm, its acceleration polytope, ellipsoids, bias arrows and acceleration-radius "
            "ball, and readouts of r*, the margin and the biases that follow every move.  "
            "Prints 'serving at http://HOST:PORT' and runs until Ctrl-C or SIGTERM.  The page "
            "has no authentication: it binds to 127.0.0.1 unless --host says otherwise."
        ),
    )
    add_robot_arguments(parser)
    parser.add_argument(
        "--host",
        default=DEFAULT_HOST,
        help="address to bind (default 127.0.0.1; any other is reachable without a password)",
    )
    parser.add_argument(
        "--port",
        type=count_arg("--port"),
        default=8080,
        help="port (default 8080; 0 picks a free one)",
    )
    parser.add_argument("--no-browser", action="store_true", help="do not open a browser")
    parser.add_argument(
        "--trajectory",
        type=Path,
        default=None,
        metavar="FILE.csv",
        help="a trajectory CSV (t, q1..qn[, qd1..qdn], as for 'dynmanip trajectory') to play",
    )
    parser.add_argument("--q", type=vector_arg("--q"), default=None, help="starting positions, rad")
    parser.add_argument(
        "--qd", type=vector_arg("--qd"), default=None, help="starting velocities, rad/s"
    )
    parser.add_argument(
        "--no-meshes", action="store_true", help="draw the links as segments, not URDF meshes"
    )
    parser.set_defaults(func=run, options=option_names(parser))


def _check_bind(host: str, port: int) -> None:
    """Refuse an address this machine cannot listen on (viser would wait for it forever)."""
    if not 0 <= port <= 65535:
        raise CLIError(f"--port must be in 0..65535, got {port}")
    try:
        infos = socket.getaddrinfo(host, None, type=socket.SOCK_STREAM)
    except socket.gaierror as exc:
        raise CLIError(f"--host {host!r}: {exc.strerror}") from None
    family, _, _, _, address = infos[0]
    with socket.socket(family, socket.SOCK_STREAM) as s:
        try:
            s.bind((address[0], 0))
        except OSError as exc:
            raise CLIError(f"--host {host!r}: cannot listen there ({exc.strerror})") from None


def _url(host: str, port: int) -> str:
    shown = f"[{host}]" if ":" in host else host
    return f"http://{shown}:{port}"


class _OneLine(logging.Filter):
    """Log a connection that viser closed for a malformed message on one line, no traceback."""

    def filter(self, record: logging.LogRecord) -> bool:
        if record.exc_info and record.exc_info[1] is not None:
            exc = record.exc_info[1]
            record.msg = "closed a connection after a malformed message (%s: %s)"
            record.args = (type(exc).__name__, " ".join(str(exc).split())[:200])
            record.exc_info = None
            record.levelno, record.levelname = logging.WARNING, "WARNING"
        return True


def _setup_logging() -> None:
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("dynmanip explore: %(message)s"))
    for name in ("dynmanip.explore", "websockets"):
        logger = logging.getLogger(name)
        logger.addHandler(handler)
        logger.setLevel(logging.WARNING)
        logger.propagate = False
    logging.getLogger("websockets").addFilter(_OneLine())
    logging.getLogger("websockets.server").addFilter(_OneLine())
    # viser prints its own banner and notes through rich's console; the explorer's one
    # line on stdout is "serving at ...".
    import rich

    rich.reconfigure(stderr=True, quiet=True)


def _explorer(args, robot):
    from ..explore import Explorer, load_meshes, read_trajectory, read_visuals

    trajectory = None
    if args.trajectory is not None:
        trajectory = read_trajectory(args.trajectory, robot.n)
    visuals, meshes = [], []
    if robot.urdf_path and not args.no_meshes:
        frames = {f.name for f in robot.pinocchio_model.frames}
        loaded = load_meshes(read_visuals(robot.urdf_path, frames))
        visuals = [v for v, _ in loaded]
        meshes = loaded
    ex = Explorer(
        robot,
        trajectory=trajectory,
        visual_links=[v.link for v in visuals],
        visual_origins=[v.origin for v in visuals] or None,
    )
    return ex, meshes


def run(args: argparse.Namespace) -> int:
    if importlib.util.find_spec("viser") is None:
        raise CLIError(INSTALL_HINT)
    _check_bind(args.host, args.port)
    if "DYNMANIP_COMPILED" not in os.environ:
        # A move is one state, 1.5 ms in numpy; the default policy would load the compiled
        # kernel at the 2048th move and freeze the page for half a second (for seconds the
        # first time, while numba compiles).  A DYNMANIP_COMPILED the user set still decides.
        compiled_policy("never")
    robot = robot_from_args(args)
    explorer, meshes = _explorer(args, robot)
    for given, name in ((args.q, "--q"), (args.qd, "--qd")):
        if given is not None:
            check_joint_vector(name, given, robot)
    if args.q is not None:
        explorer.frame(args.q, args.qd)  # a state the analysis refuses fails here, in one line
    _setup_logging()
    if args.host != DEFAULT_HOST:
        sys.stderr.write(
            f"dynmanip explore: warning: serving on {args.host}, not {DEFAULT_HOST}: the "
            "explorer has no authentication; anyone who can reach this address can use it\n"
        )
    from ..explore import ExplorerApp

    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    app = ExplorerApp(explorer, host=args.host, port=args.port, meshes=meshes, q=args.q, qd=args.qd)
    try:
        if args.port and app.port != args.port:
            sys.stderr.write(
                f"dynmanip explore: warning: port {args.port} is in use; took {app.port}\n"
            )
        url = _url(args.host, app.port)
        print(f"serving at {url}", flush=True)
        if not args.no_browser:
            import webbrowser

            try:
                webbrowser.open(url)
            except Exception:  # no browser here: the URL is printed
                pass
        while not stop.wait(0.5):
            pass
    finally:
        app.close()
    return 0
