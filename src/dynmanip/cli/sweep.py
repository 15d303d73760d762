"""``dynmanip sweep``: r* with and without velocity over a grid or a sample of joint positions."""

from __future__ import annotations

import argparse
import contextlib
import logging
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from ._common import (
    CLIError,
    OutputDir,
    add_quiet_argument,
    add_robot_arguments,
    count_arg,
    held_log_records,
    number_arg,
    option_names,
    progress_bar,
    robot_from_args,
    vector_arg,
)
from ._units import radius_unit


def register(sub) -> None:
    parser = sub.add_parser(
        "sweep",
        help="distribution of r* with and without velocity over the workspace",
        description=(
            "Evaluate the acceleration radius r* over a grid (--grid K: K points per joint "
            "over the joint limits) or a seeded uniform sample (--samples N --seed S) of joint "
            "positions, at rest and moving at joint speed --speed along --direction (default: "
            "a random direction per state). Writes a histogram (PNG/SVG + CSV), the worst "
            "states (CSV) and summary.json with the global acceleration radius (min r*). "
            "Runs in this process, or on Dask with --workers N or --scheduler ADDRESS."
        ),
    )
    add_robot_arguments(parser)
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument(
        "--grid",
        type=count_arg("--grid"),
        default=None,
        metavar="K",
        help="K points per joint over its limits: K^n states for n joints (at most 1e10)",
    )
    mode.add_argument(
        "--samples",
        type=count_arg("--samples"),
        default=None,
        metavar="N",
        help="uniform samples (at most 1e10)",
    )
    parser.add_argument(
        "--seed", type=count_arg("--seed"), default=0, help="seed of samples/directions (0)"
    )
    parser.add_argument(
        "--speed", type=number_arg("--speed"), default=1.0, help="joint speed |qd| rad/s (1.0)"
    )
    parser.add_argument(
        "--direction",
        type=vector_arg("--direction"),
        default=None,
        help="joint-space direction of qd, n entries (default: random per state)",
    )
    parser.add_argument(
        "--bins", type=count_arg("--bins"), default=40, help="histogram bins (40; at most 10000)"
    )
    parser.add_argument(
        "--r-max",
        type=number_arg("--r-max"),
        default=None,
        help="upper histogram edge m/s^2 (default: auto)",
    )
    parser.add_argument(
        "--worst",
        type=count_arg("--worst"),
        default=10,
        help="worst states to list (10; at most 100000)",
    )
    parser.add_argument(
        "--chunk-size",
        type=count_arg("--chunk-size"),
        default=4096,
        help="states per chunk (4096; at most 100000)",
    )
    where = parser.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        type=count_arg("--workers"),
        default=None,
        help="start a local Dask cluster of N worker processes (at most 256)",
    )
    where.add_argument("--scheduler", default=None, help="address of a Dask scheduler")
    parser.add_argument(
        "--timeout",
        type=number_arg("--timeout"),
        default=None,
        metavar="SECONDS",
        help="with --workers/--scheduler: seconds to wait for any answer from the cluster "
        "(default: 30, at most 3600)",
    )
    parser.add_argument("--out", required=True, type=Path, help="output directory")
    add_quiet_argument(parser)
    parser.set_defaults(func=run, options=option_names(parser))


def _connect(address: str, timeout: float):
    """A ``distributed.Client`` for ``address`` that gives up after ``timeout`` seconds.

    ``Client(address, timeout=...)`` bounds the TCP connection but not the
    handshake that follows it: a listener that accepts and never answers
    hangs it forever.  Starting the client with ``callback_timeout`` bounds
    the whole start.
    """
    from distributed import Client

    class _BoundedClient(Client):
        def start(self, **kwargs):
            try:
                super().start(callback_timeout=timeout, **kwargs)
            except BaseException:
                with contextlib.suppress(Exception):
                    self.close(timeout=timeout)
                raise

    return _BoundedClient(address, timeout=timeout)


def _import_dask():
    """``dask`` and ``distributed.LocalCluster``; importing them also sets up their loggers."""
    try:
        import dask
        from distributed import LocalCluster
    except ImportError:
        raise CLIError("--workers/--scheduler need Dask: pip install 'dynmanip[dask]'") from None
    return dask, LocalCluster


@contextlib.contextmanager
def _dask(args, timeout: float) -> Iterator[Any]:
    """The Dask client the options ask for (scheduler or local cluster), closed afterwards.

    Every connection Dask opens meanwhile times out after ``timeout``.
    """
    from ..sweep import describe_failure

    dask, LocalCluster = _import_dask()
    seconds = f"{timeout:g}s"
    with contextlib.ExitStack() as stack:
        stack.enter_context(dask.config.set({"distributed.comm.timeouts.connect": seconds}))
        if args.scheduler is not None:
            where = f"the Dask scheduler {args.scheduler}"
            try:
                client = _connect(args.scheduler, timeout)
            except TimeoutError:
                raise CLIError(f"no answer from {where} within {timeout:g} s (--timeout)") from None
            except OSError as exc:
                raise CLIError(f"cannot reach {where}: {describe_failure(exc)}") from None
            except MemoryError:  # Dask read another service's greeting as a frame length
                raise CLIError(f"{args.scheduler} does not speak Dask's protocol") from None
            except ValueError as exc:  # a malformed address
                raise CLIError(f"--scheduler: {exc}") from None
        else:
            where = f"a local Dask cluster of {args.workers} worker(s)"
            # The workers' scratch space (dask-scratch-space) goes to a folder removed after
            # the cluster closes, not to the working or the temporary directory.
            scratch = stack.enter_context(
                tempfile.TemporaryDirectory(prefix="dynmanip-dask-", ignore_cleanup_errors=True)
            )
            stack.enter_context(dask.config.set({"temporary-directory": scratch}))  # scheduler
            cluster = LocalCluster(
                local_directory=scratch,
                n_workers=args.workers,
                threads_per_worker=1,
                dashboard_address=":0",
                processes=True,
                silence_logs=logging.CRITICAL,  # the workers' logs would be lines on stderr
            )
            stack.callback(_close, cluster, timeout)
            try:
                client = _connect(cluster.scheduler_address, timeout)
            except (OSError, TimeoutError) as exc:
                raise CLIError(f"cannot start {where}: {describe_failure(exc)}") from None
        stack.callback(_close, client, timeout)
        yield client


def _close(obj, timeout: float) -> None:
    with contextlib.suppress(Exception):
        obj.close(timeout=timeout)


def run(args: argparse.Namespace) -> int:
    from .._validation import DEFAULT_TIMEOUT, MAX_WORKERS, check_count, check_timeout
    from ..plotting import radius_histogram_figure
    from ..report import save_figure, write_csv, write_json
    from ..sweep import ClusterError, check_reductions, sweep, sweep_spec

    robot = robot_from_args(args)
    states = {
        "grid": args.grid,
        "samples": args.samples,
        "seed": args.seed,
        "speed": args.speed,
        "direction": args.direction,
        "chunk_size": args.chunk_size,
    }
    # Validate everything before any side effect (folder, progress bar, cluster).
    sweep_spec(robot, **states)
    check_reductions(args.bins, args.worst, args.r_max)
    if args.workers is not None:
        if args.workers < 1:
            raise CLIError(f"--workers must be at least 1, got {args.workers}")
        check_count("workers", args.workers, maximum=MAX_WORKERS, why="processes on this machine")
    on_dask = args.workers is not None or args.scheduler is not None
    if args.timeout is not None and not on_dask:
        raise CLIError("--timeout applies to --workers or --scheduler")
    timeout = check_timeout("timeout", DEFAULT_TIMEOUT if args.timeout is None else args.timeout)
    out = OutputDir(args.out)  # checked now, made only when there is something to write
    count = args.grid**robot.n if args.grid is not None else args.samples
    mode = f"grid {args.grid}^{robot.n}" if args.grid is not None else f"{args.samples} samples"
    with out:
        with contextlib.ExitStack() as stack:
            client = None
            if on_dask:
                _import_dask()  # before holding its log records: the import makes its loggers
                stack.enter_context(held_log_records())
                client = stack.enter_context(_dask(args, timeout))
            bar = stack.enter_context(
                progress_bar(
                    total=count,
                    unit="state",
                    delay=0.5,  # quick runs and early errors print no bar
                    desc=f"sweep {robot.name}, {mode}",  # what runs, while it runs
                    args=args,
                )
            )
            try:
                result = sweep(
                    robot,
                    **states,
                    bins=args.bins,
                    r_max=args.r_max,
                    worst=args.worst,
                    client=client,
                    progress=bar.update,
                    timeout=timeout if on_dask else None,
                )
            except ClusterError as exc:
                raise CLIError(str(exc)) from None

        st = result.stats
        edges = st.edges
        folder = out.make()  # only now: a failed sweep leaves no folder behind
        write_csv(
            folder / "radius_histogram.csv",
            {
                "bin_low": edges[:-1],
                "bin_high": edges[1:],
                "count_moving": st.hist_moving,
                "count_static": st.hist_static,
            },
        )
        worst_cols = {
            "state": st.worst_index,
            "radius_moving": st.worst_moving,
            "radius_static": st.worst_static,
        }
        for j in range(robot.n):
            worst_cols[f"q{j + 1}"] = st.worst_q[:, j]
        for j in range(robot.n):
            worst_cols[f"qd{j + 1}"] = st.worst_qd[:, j]
        write_csv(folder / "worst_states.csv", worst_cols)
        summary = result.to_dict()
        write_json(folder / "summary.json", summary)
        save_figure(radius_histogram_figure(result), folder / "radius_histogram")
    print(f"robot: {robot.name}  states: {summary['states']} ({mode}, seed {args.seed})")
    print(f"joint speed |qd| = {args.speed:g} rad/s, direction: {summary['direction_mode']}")
    print(f"scheduler: {result.scheduler}")
    unit = radius_unit(robot)
    print(
        f"global acceleration radius (min r*): moving {result.global_radius:.4f} {unit}, "
        f"at rest {result.global_radius_static:.4f} {unit}"
    )
    print(
        f"mean r*: moving {result.mean_radius:.4f} {unit}, at rest {result.mean_radius_static:.4f}"
        f" {unit}; r* = 0 at {st.zero_moving} moving / {st.zero_static} resting states"
    )
    print(f"wrote {out.path}/radius_histogram.png|svg|csv, worst_states.csv, summary.json")
    return 0
