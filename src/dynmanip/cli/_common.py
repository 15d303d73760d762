"""Argument helpers shared by the subcommands."""

from __future__ import annotations

import argparse
import json
import logging
import math
import os
import shutil
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "CLIError",
    "OutputDir",
    "parse_vector",
    "add_robot_arguments",
    "add_actuator_arguments",
    "with_actuators_from_args",
    "robot_from_args",
    "vector_arg",
    "number_arg",
    "count_arg",
    "dump_json",
    "format_vector",
    "option_names",
    "progress_bar",
    "add_quiet_argument",
    "show_progress",
    "held_log_records",
]


class CLIError(ValueError):
    """A user error reported as one line on stderr with exit status 2."""


def parse_vector(text: str, name: str | None = "vector", *, finite: bool = True) -> np.ndarray:
    """Parse ``"1.5,-0.2, 3"`` (commas and/or spaces) into a finite float vector.

    Each entry follows the package's one number grammar
    (:func:`dynmanip._grammar.parse_number`, shared with the CSV reader):
    decimal literals and multiples of pi such as ``pi/2`` or ``-pi/2``.
    Error messages start with ``name:`` unless ``name`` is None.  With
    ``finite=False`` the words ``inf`` and ``nan`` pass, for an option whose
    own check names its range.
    """
    from .._grammar import parse_number

    where = f"{name}: " if name else ""
    shown = text if len(text) <= 80 else text[:80] + "..."
    fields = [f.strip() for f in text.split(",")] if "," in text else text.split()
    if not text.strip():
        raise CLIError(f"{where}expected comma-separated numbers, got {shown!r}")
    if any(not f for f in fields):
        raise CLIError(f"{where}empty entry in {shown!r}")
    values = []
    for p in (p for f in fields for p in f.split()):
        try:
            values.append(parse_number(p, finite=finite))
        except ValueError as exc:
            raise CLIError(f"{where}{exc} (in {shown!r})") from None
    return np.array(values, dtype=float)


def _arg_type(name: str, parse, errors):
    """An argparse ``type=`` calling ``parse(text)``; its ``errors`` become argparse's, which
    prefix "argument NAME:" (the function's ``__name__``, the option)."""

    def convert(text: str):
        try:
            return parse(text)
        except errors as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    convert.__name__ = name  # argparse shows this name in its messages
    return convert


def vector_arg(name: str, *, finite: bool = True):
    """An argparse ``type=`` that parses a vector and names the option on error."""
    return _arg_type(name, lambda text: parse_vector(text, None, finite=finite), CLIError)


def number_arg(name: str):
    """An argparse ``type=`` for one number of the package's grammar (``2.5``, ``pi/2``).

    ``inf`` and ``nan`` pass, so that the option's own check names its range
    (``--speed must be a finite non-negative number ...``).
    """
    from .._grammar import parse_number

    return _arg_type(name, lambda text: parse_number(text, finite=False), ValueError)


def count_arg(name: str):
    """An argparse ``type=`` for a whole number (``800``, ``-1``, ``1e6``; not ``1_0``, ``2.5``)."""
    from .._grammar import parse_count

    return _arg_type(name, parse_count, ValueError)


def option_names(parser: argparse.ArgumentParser, **aliases: str) -> dict[str, str]:
    """Library argument names -> the subcommand's options (``tau_limits`` -> ``--tau-limits``).

    Every option's destination maps to its first long spelling; ``aliases``
    add library names that differ from the destinations (``drive="--drive-joint"``).
    """
    names = {}
    for action in parser._actions:
        long = [s for s in action.option_strings if s.startswith("--")]
        if long and action.dest != "help":
            names[action.dest] = long[0]
    names.update(aliases)
    return names


def add_actuator_arguments(parser, *, qd_limits: bool = True) -> None:
    """Add the actuator options (:mod:`dynmanip.actuators`) to a parser or argument group.

    ``--no-load-speed``, ``--viscous``, ``--coulomb`` and (unless ``qd_limits``
    is False: a subcommand with a ``--qd-limits`` of its own) ``--qd-limits``;
    each one number for every joint or one per joint.
    """
    each = "one number for every joint or one per joint, comma-separated"
    parser.add_argument(
        "--no-load-speed",
        type=vector_arg("--no-load-speed", finite=False),
        default=None,
        metavar="OMEGA0",
        help="motor no-load speeds rad/s: the available torque falls along the torque-speed "
        f"line tau_lim min(1, 1 -+ qd/omega0) ({each}; inf: none; default: none)",
    )
    parser.add_argument(
        "--viscous",
        type=vector_arg("--viscous", finite=False),
        default=None,
        metavar="B",
        help=f"viscous friction N m s/rad, tau_f = B qd + F sign(qd) ({each}; default 0)",
    )
    parser.add_argument(
        "--coulomb",
        type=vector_arg("--coulomb", finite=False),
        default=None,
        metavar="F",
        help=f"Coulomb friction N m ({each}; default 0)",
    )
    if qd_limits:
        parser.add_argument(
            "--qd-limits",
            type=vector_arg("--qd-limits", finite=False),
            default=None,
            metavar="QD_MAX",
            help=f"joint-speed limits rad/s; a state beyond them is flagged ({each}; inf: "
            "none; default: the URDF's velocity limits, else none)",
        )
        parser.set_defaults(actuator_qd_limits=True)


def with_actuators_from_args(robot, args: argparse.Namespace):
    """``robot`` with the actuator options of ``args`` applied (the robot itself without any)."""
    given = {
        "no_load_speed": args.no_load_speed,
        "viscous": args.viscous,
        "coulomb": args.coulomb,
    }
    if getattr(args, "actuator_qd_limits", False):
        given["qd_limits"] = args.qd_limits
    given = {key: value for key, value in given.items() if value is not None}
    return robot.with_actuators(**given) if given else robot


def add_robot_arguments(parser: argparse.ArgumentParser, *, qd_limits: bool = True) -> None:
    """Add ``--robot`` / ``--urdf --frame``, the model and the actuator options to a subcommand.

    ``qd_limits=False`` leaves ``--qd-limits`` out (a subcommand that has its own).
    """
    group = parser.add_argument_group("robot model")
    group.add_argument(
        "--robot", default=None, help="a named robot (default: chiacchio3); see 'dynmanip robots'"
    )
    group.add_argument("--urdf", default=None, help="path to a URDF file of a fixed-base arm")
    group.add_argument("--frame", default=None, help="end-effector frame of the URDF")
    group.add_argument(
        "--axes",
        default=None,
        metavar="AXES",
        help="task components of the end-effector frame, comma-separated from "
        "x,y,z (linear, m/s^2) and rx,ry,rz (angular, rad/s^2), in world axes; "
        "compact 'xz' works for linear ones (default: xy for planar arms, xyz otherwise)",
    )
    group.add_argument(
        "--task-scale",
        type=vector_arg("--task-scale"),
        default=None,
        metavar="W",
        help="positive weight per task component, comma-separated, under which r* and the "
        "margin are measured; needed for r* on a task mixing linear and angular components "
        "(e.g. 1,1,1,0.1,0.1,0.1 counts 1 rad/s^2 as 0.1 m/s^2)",
    )
    group.add_argument(
        "--lock",
        default=None,
        metavar="JOINTS",
        help="URDF joints to hold at their neutral position, comma-separated "
        "(gripper fingers, a floating base)",
    )
    group.add_argument(
        "--allow-invalid-inertia",
        action="store_true",
        help="load URDF inertias that no body can have (not positive semi-definite, "
        "or violating the triangle inequality) instead of refusing the file",
    )
    group.add_argument(
        "--tau-limits",
        type=vector_arg("--tau-limits"),
        default=None,
        help="symmetric torque limits N m, comma-separated (default: from the model)",
    )
    group.add_argument(
        "--gravity",
        type=number_arg("--gravity"),
        default=9.81,
        help="gravitational acceleration m/s^2 (9.81)",
    )
    group.add_argument(
        "--payload",
        type=number_arg("--payload"),
        default=0.0,
        help="point payload at the tip, kg (planar arms)",
    )
    add_actuator_arguments(parser.add_argument_group("actuators"), qd_limits=qd_limits)


def robot_from_args(args: argparse.Namespace):
    """The Robot the user asked for, with its actuator options; or CLIError/ValueError."""
    return with_actuators_from_args(_model_from_args(args), args)


def _model_from_args(args: argparse.Namespace):
    from ..robot import Robot, load_robot

    if not math.isfinite(args.gravity) or args.gravity < 0:
        raise CLIError(f"--gravity must be a finite non-negative number, got {args.gravity}")
    if args.urdf is not None:
        if args.robot is not None:
            raise CLIError("give either --robot or --urdf, not both")
        if not args.frame:
            raise CLIError("--urdf needs --frame NAME (the end-effector frame)")
        if args.payload:
            raise CLIError("--payload applies to named planar arms; add the payload to the URDF")
        return Robot.from_urdf(
            args.urdf,
            args.frame,
            axes=args.axes or "xyz",
            task_scale=args.task_scale,
            tau_limits=args.tau_limits,
            gravity=args.gravity,
            locked_joints=_joint_list(args.lock),
            allow_invalid_inertia=args.allow_invalid_inertia,
        )
    for given, option in ((args.frame, "--frame"), (args.lock, "--lock")):
        if given is not None:
            raise CLIError(f"{option} applies to --urdf models")
    if args.allow_invalid_inertia:
        raise CLIError("--allow-invalid-inertia applies to --urdf models")
    if args.robot is not None and not args.robot.strip():
        raise CLIError("--robot needs a name; see 'dynmanip robots'")
    robot = load_robot(
        args.robot or "chiacchio3",
        gravity=args.gravity,
        payload=args.payload,
        axes=args.axes,
        task_scale=args.task_scale,
    )
    if args.tau_limits is not None:
        robot = robot.with_limits(tau_limits=args.tau_limits)
    return robot


def _joint_list(text: str | None) -> list[str]:
    if text is None:
        return []
    names = [name.strip() for name in text.split(",")]
    if not all(names):
        raise CLIError(f"--lock: expected comma-separated joint names, got {text!r}")
    return names


def format_vector(arr, *, width: int = 9, sep: str = "  ") -> str:
    """``[  1.0000  -2.5000]`` with 4 decimals; a matrix gives one such line per row.

    Round-off below 5e-13 prints as 0, so no "-0.0000" appears.
    """
    a = np.atleast_1d(np.asarray(arr, dtype=float))
    a = np.where(np.abs(a) < 5e-13, 0.0, a)
    if a.ndim == 1:
        return "[" + sep.join(f"{v:{width}.4f}" for v in a) + "]"
    return "\n".join(format_vector(row, width=width, sep=sep) for row in a)


class OutputDir:
    """An output folder: checked before the work, made when the first file is written,
    and removed again when the run fails.

    Use as a context manager around the work and the writing, and call
    :meth:`make` just before the first file is written::

        out = OutputDir(args.out)          # checks only; creates nothing
        with out:
            result = compute()             # an error here leaves no folder behind
            write_csv(out.make() / "x.csv", ...)

    A path with ``..`` is resolved first, so ``a/../../x`` makes ``../x`` and no
    stray ``a``.  On failure only the folders this run created are removed
    (with what was written into them); a folder that existed is left as it was.

    Parameters
    ----------
    path : path-like
        The folder the user named.
    option : str, default "--out"
        The option that named it, for the messages.

    Raises
    ------
    CLIError
        When the folder exists as a file, or a parent is a file or not writable.
    """

    def __init__(self, path: str | os.PathLike, option: str = "--out") -> None:
        given = Path(path)
        real = Path(os.path.realpath(given))
        #: Where to write: the given path, resolved when it has "..".
        self.path = real if ".." in given.parts else given
        if real.exists() and not real.is_dir():
            raise CLIError(f"{option}: {given} exists and is not a folder")
        existing = real
        while not existing.exists():
            existing = existing.parent
        if not existing.is_dir():
            raise CLIError(f"{option}: cannot make {given}: {existing} is not a folder")
        if not os.access(existing, os.W_OK | os.X_OK):
            raise CLIError(f"{option}: cannot make {given}: {existing} is not writable")
        # The outermost folder this run would create: the one to remove on failure.
        missing = real.relative_to(existing).parts
        self._created = existing / missing[0] if missing else None

    def make(self) -> Path:
        """Make the folder (and its missing parents); returns :attr:`path`."""
        self.path.mkdir(parents=True, exist_ok=True)
        return self.path

    def __enter__(self) -> OutputDir:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is not None and self._created is not None and self._created.exists():
            shutil.rmtree(self._created, ignore_errors=True)


def add_quiet_argument(parser: argparse.ArgumentParser) -> None:
    """``--quiet`` (alias ``--no-progress``): no progress bar; none is drawn off a terminal."""
    parser.add_argument(
        "--quiet",
        "--no-progress",
        dest="quiet",
        action="store_true",
        help="no progress bar (one is drawn on stderr only when it is a terminal)",
    )


def show_progress(args: argparse.Namespace) -> bool:
    """Whether to draw a progress bar: stderr is a terminal and ``--quiet`` was not given."""
    if getattr(args, "quiet", False):
        return False
    try:
        return bool(sys.stderr.isatty())
    except (AttributeError, ValueError):  # a closed or replaced stderr
        return False


@contextmanager
def progress_bar(args: argparse.Namespace | None = None, **kwargs) -> Iterator[Any]:
    """A tqdm bar on stderr that leaves no line behind when the command fails.

    A finished bar stays on screen as its own line; after an error it is
    erased, so that the error stays the only line on stderr.  With ``args``,
    the bar is drawn only where :func:`show_progress` says so (``disable=``
    in ``kwargs`` can silence it further).
    """
    from tqdm import tqdm

    if args is not None:
        kwargs["disable"] = kwargs.get("disable", False) or not show_progress(args)
    bar = tqdm(file=sys.stderr, **kwargs)
    try:
        yield bar
    except BaseException:
        bar.leave = False
        raise
    finally:
        bar.close()


@contextmanager
def held_log_records() -> Iterator[list]:
    """Hold what libraries log while a command runs, as :func:`main` holds warnings.

    Every handler of every logger that exists now (and Python's last-resort
    stderr handler, when the root logger has none) is replaced by one that
    keeps the records.  After success each record goes to the handlers that
    would have emitted it; after a failure they are dropped, so that the
    error stays the only line on stderr.  Loggers a library creates later
    are not held (hold again after importing it, as ``sweep`` does for Dask).
    Yields the list of held records; clearing it drops them.
    """
    held: list[tuple[logging.Logger, logging.LogRecord]] = []

    class _Hold(logging.Handler):
        def __init__(self, owner: logging.Logger) -> None:
            super().__init__()
            self.owner = owner

        def emit(self, record: logging.LogRecord) -> None:
            held.append((self.owner, record))

    root = logging.getLogger()
    loggers = [root] + [
        lg
        for lg in list(logging.Logger.manager.loggerDict.values())
        if isinstance(lg, logging.Logger)
    ]
    saved = {lg: lg.handlers[:] for lg in loggers if lg.handlers}
    last_resort = root not in saved
    for lg in [*saved, *([root] if last_resort else [])]:
        lg.handlers = [_Hold(lg)]
    try:
        yield held
    finally:
        for lg, handlers in saved.items():
            lg.handlers = handlers
        if last_resort:
            root.handlers = []
    caught_below_root = {id(r) for lg, r in held if lg is not root}
    for lg, record in held:  # only reached on success
        if lg is root and last_resort:
            if id(record) in caught_below_root or logging.lastResort is None:
                continue
            handlers = [logging.lastResort]
        else:
            handlers = saved[lg]
        for handler in handlers:
            if record.levelno >= handler.level:
                handler.handle(record)


def dump_json(obj: Any, stream=None) -> None:
    """Write ``obj`` as JSON (numpy types converted, NaN/inf become null) and a newline."""
    from ..report import to_jsonable

    stream = sys.stdout if stream is None else stream
    json.dump(to_jsonable(obj), stream, indent=2, allow_nan=False)
    stream.write("\n")
