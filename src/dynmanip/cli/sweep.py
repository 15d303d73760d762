"""``dynmanip sweep``: r* with and without velocity over a grid or a sample of joint positions."""

from __future__ import annotations

import argparse
from pathlib import Path

from ._common import (
    CLIError,
    add_robot_arguments,
    count_arg,
    number_arg,
    option_names,
    progress_bar,
    robot_from_args,
    vector_arg,
)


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
        help="points per joint (K^n states, at most 1e10)",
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
        "--workers", type=count_arg("--workers"), default=None, help="start a local Dask cluster"
    )
    where.add_argument("--scheduler", default=None, help="address of a Dask scheduler")
    parser.add_argument("--out", required=True, type=Path, help="output directory")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.set_defaults(func=run, options=option_names(parser))


def _dask_client(args):
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise CLIError("--workers/--scheduler need Dask: pip install 'dynmanip[dask]'") from None
    if args.scheduler is not None:
        try:
            return Client(args.scheduler, timeout="10s"), None
        except OSError as exc:
            raise CLIError(f"cannot reach the Dask scheduler {args.scheduler}: {exc}") from None
    cluster = LocalCluster(
        n_workers=args.workers, threads_per_worker=1, dashboard_address=":0", processes=True
    )
    return Client(cluster), cluster


def run(args: argparse.Namespace) -> int:
    from .._validation import MAX_WORKERS, check_count
    from ..plotting import radius_histogram_figure
    from ..report import save_figure, write_csv, write_json
    from ..sweep import check_reductions, sweep, sweep_spec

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
    client = cluster = None
    if args.workers is not None or args.scheduler is not None:
        client, cluster = _dask_client(args)
    try:
        count = args.grid**robot.n if args.grid is not None else args.samples
        with progress_bar(
            total=count if isinstance(count, int) and count > 0 else None,
            unit="state",
            delay=0.5,  # quick runs and early errors print no bar
            disable=args.no_progress,
        ) as bar:
            result = sweep(
                robot,
                **states,
                bins=args.bins,
                r_max=args.r_max,
                worst=args.worst,
                client=client,
                progress=bar.update,
            )
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()

    st = result.stats
    edges = st.edges
    args.out.mkdir(parents=True, exist_ok=True)
    write_csv(
        args.out / "radius_histogram.csv",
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
    write_csv(args.out / "worst_states.csv", worst_cols)
    summary = result.to_dict()
    write_json(args.out / "summary.json", summary)
    save_figure(radius_histogram_figure(result), args.out / "radius_histogram")
    mode = f"grid {args.grid}^{robot.n}" if args.grid is not None else f"{args.samples} samples"
    print(f"robot: {robot.name}  states: {summary['states']} ({mode}, seed {args.seed})")
    print(f"joint speed |qd| = {args.speed:g} rad/s, direction: {summary['direction_mode']}")
    print(f"scheduler: {result.scheduler}")
    print(
        f"global acceleration radius (min r*): moving {result.global_radius:.4f} m/s^2, "
        f"at rest {result.global_radius_static:.4f} m/s^2"
    )
    print(
        f"mean r*: moving {result.mean_radius:.4f} m/s^2, at rest {result.mean_radius_static:.4f}"
        f" m/s^2; r* = 0 at {st.zero_moving} moving / {st.zero_static} resting states"
    )
    print(f"wrote {args.out}/radius_histogram.png|svg|csv, worst_states.csv, summary.json")
    return 0
