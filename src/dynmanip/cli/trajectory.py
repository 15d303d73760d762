"""``dynmanip trajectory``: the capability along a joint trajectory read from a CSV file."""

from __future__ import annotations

import argparse
import csv
import math
import sys
from pathlib import Path

import numpy as np

from ._common import CLIError, add_robot_arguments, robot_from_args, vector_arg

__all__ = ["read_trajectory_csv", "TrajectoryInput", "register", "run"]


class TrajectoryInput:
    """A trajectory read from CSV.

    Attributes
    ----------
    t : (N,) ndarray
        Time stamps in s, strictly increasing.
    q : (N, n) ndarray
        Joint positions.
    qd : (N, n) ndarray
        Joint velocities: read, or differentiated from ``q``.
    differentiated : bool
        True when the file had no qd columns and ``qd`` is ``np.gradient(q, t)``.
    """

    def __init__(self, t, q, qd, differentiated: bool) -> None:
        self.t, self.q, self.qd, self.differentiated = t, q, qd, differentiated


def read_trajectory_csv(path: Path, n: int) -> TrajectoryInput:
    """Read ``t, q1..qn[, qd1..qdn]`` from a CSV file with a header row.

    Columns may come in any order; every cell must be a finite number.  When
    the qd columns are absent the velocities are ``np.gradient(q, t, axis=0)``
    (second-order central differences inside, first-order at the ends).

    Raises
    ------
    CLIError
        Naming the file and, for a bad cell, its line, data row and column.
    """
    path = Path(path)
    name = path.name
    q_cols = [f"q{i}" for i in range(1, n + 1)]
    qd_cols = [f"qd{i}" for i in range(1, n + 1)]
    expected = f"t, q1..q{n}[, qd1..qd{n}]"
    try:
        with path.open(newline="", encoding="utf-8-sig") as fh:  # a BOM is not part of "t"
            rows = list(csv.reader(fh))
    except OSError as exc:
        raise CLIError(f"cannot read {path}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise CLIError(f"{name}: not a text CSV file") from None
    if not rows or not any(cell.strip() for cell in rows[0]):
        raise CLIError(f"{name}: empty file; expected a header row {expected}")
    header = [cell.strip() for cell in rows[0]]
    dupes = sorted({h for h in header if header.count(h) > 1})
    if dupes:
        raise CLIError(f"{name}: repeated columns {', '.join(dupes)}")
    has_qd = any(h in qd_cols for h in header)
    wanted = ["t", *q_cols, *(qd_cols if has_qd else [])]
    missing = [c for c in wanted if c not in header]
    extra = [c for c in header if c not in wanted]
    if missing or extra:
        parts = []
        if missing:
            parts.append(f"missing {', '.join(missing)}")
        if extra:
            parts.append(f"unexpected {', '.join(extra)}")
        raise CLIError(
            f"{name}: expected columns {expected} for a {n}-joint robot; {'; '.join(parts)}"
        )
    index = {h: i for i, h in enumerate(header)}
    data = []
    for line_no, row in enumerate(rows[1:], start=2):
        if not any(cell.strip() for cell in row):
            continue  # blank line
        if len(row) != len(header):
            raise CLIError(
                f"{name}: line {line_no} (data row {line_no - 1}) has {len(row)} cells, "
                f"the header has {len(header)}"
            )
        values = []
        for col in wanted:
            cell = row[index[col]].strip()
            where = f"{name}: line {line_no} (data row {line_no - 1}), column {col}"
            try:
                v = float(cell)
            except ValueError:
                raise CLIError(f"{where}: {cell!r} is not a number") from None
            if not math.isfinite(v):
                raise CLIError(f"{where}: {cell!r} is not a finite number")
            values.append(v)
        data.append(values)
    if not data:
        raise CLIError(f"{name}: no data rows after the header")
    arr = np.array(data)
    t, q = arr[:, 0], arr[:, 1 : n + 1]
    if t.size > 1:
        bad = np.flatnonzero(np.diff(t) <= 0)
        if bad.size:
            k = int(bad[0]) + 1  # 0-based data row that fails
            raise CLIError(
                f"{name}: column t must increase strictly; data row {k + 1} has t = {t[k]:g} "
                f"after t = {t[k - 1]:g}"
            )
    if has_qd:
        return TrajectoryInput(t, q, arr[:, n + 1 :], differentiated=False)
    if t.size < 2:
        raise CLIError(f"{name}: at least two rows are needed to differentiate q (no qd columns)")
    return TrajectoryInput(t, q, np.gradient(q, t, axis=0), differentiated=True)


def register(sub) -> None:
    parser = sub.add_parser(
        "trajectory",
        help="acceleration capability along a joint trajectory (CSV in, CSV and plots out)",
        description=(
            "Read t, q1..qn[, qd1..qdn] from a CSV file (velocities by differentiation of q "
            "when absent), compute at every step the biases x_vel and x_grav, the acceleration "
            "polytope, r*, the signed margin and the ellipsoid radii (batched), and write "
            "results.csv, plots of r*, |x_vel| and |x_grav| over time, and the polytope at "
            "chosen instants."
        ),
    )
    add_robot_arguments(parser)
    parser.add_argument("--input", required=True, type=Path, help="trajectory CSV file")
    parser.add_argument("--out", required=True, type=Path, help="output directory")
    parser.add_argument(
        "--instants",
        type=vector_arg("--instants"),
        default=None,
        help="times (s) at which to draw the polytope (default: start, middle, end)",
    )
    parser.add_argument(
        "--direction",
        type=vector_arg("--direction"),
        default=None,
        help="task-space direction for the directional capability",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from ..batch import analyze_batch
    from ..report import write_csv, write_json

    robot = robot_from_args(args)
    if robot.m not in (2, 3):
        raise CLIError(
            f"trajectory draws 2-D or 3-D polytopes; the task space here has {robot.m} axis "
            "(use --axes with two or three of x, y, z)"
        )
    if args.direction is not None and args.direction.size != robot.m:
        raise CLIError(f"--direction must have {robot.m} entries, got {args.direction.size}")
    traj = read_trajectory_csv(args.input, robot.n)
    instants = _instant_indices(traj.t, args.instants)
    N = traj.t.size
    with tqdm(total=N, unit="step", disable=args.no_progress or N < 2000, file=sys.stderr) as bar:
        res = analyze_batch(
            robot,
            traj.q,
            traj.qd,
            direction=args.direction,
            chunk_size=1024,
            facets=False,
            progress=bar.update,
        )
    args.out.mkdir(parents=True, exist_ok=True)
    cols = {"t": traj.t, **res.columns(axis_names=_axis_names(robot))}
    write_csv(args.out / "results.csv", cols)
    _time_plot(traj, res, instants, args.out / "capability_vs_time")
    drawn = [_polytope_plot(robot, traj, i, args.out, instants) for i in instants]
    source = "differentiated from q (np.gradient over t)" if traj.differentiated else "read"
    summary = {
        "robot": robot.name,
        "input": str(args.input),
        "steps": int(N),
        "duration": float(traj.t[-1] - traj.t[0]),
        "qd": source,
        "radius_min": float(res.radius.min()),
        "radius_min_t": float(traj.t[int(np.argmin(res.radius))]),
        "radius_max": float(res.radius.max()),
        "steps_with_zero_radius": int(np.sum(res.radius <= 0)),
        "x_vel_norm_max": float(np.linalg.norm(res.x_vel, axis=1).max()),
        "x_grav_norm_max": float(np.linalg.norm(res.x_grav, axis=1).max()),
        "polytopes_at": [float(traj.t[i]) for i in instants],
    }
    write_json(args.out / "summary.json", summary)
    print(f"robot: {robot.name}  steps: {N}  duration: {summary['duration']:g} s")
    print(f"joint velocities: {source}")
    print(
        f"r*: min {summary['radius_min']:.4f} m/s^2 at t = {summary['radius_min_t']:g} s, "
        f"max {summary['radius_max']:.4f}; r* = 0 at {summary['steps_with_zero_radius']} steps"
    )
    print(
        f"max |x_vel| {summary['x_vel_norm_max']:.4f} m/s^2, "
        f"max |x_grav| {summary['x_grav_norm_max']:.4f} m/s^2"
    )
    print(f"wrote {args.out}/results.csv, capability_vs_time.png|svg|csv, {', '.join(drawn)}")
    return 0


def _instant_indices(t: np.ndarray, instants) -> list[int]:
    if instants is None:
        idx = [0, t.size // 2, t.size - 1]
    else:
        lo, hi = t[0], t[-1]
        outside = [v for v in instants if v < lo - 1e-12 or v > hi + 1e-12]
        if outside:
            raise CLIError(
                f"--instants must lie in the trajectory's time range [{lo:g}, {hi:g}] s, "
                f"got {', '.join(f'{v:g}' for v in outside)}"
            )
        idx = [int(np.argmin(np.abs(t - v))) for v in instants]
    return list(dict.fromkeys(idx))  # unique, in order


def _time_plot(traj, res, instants, stem: Path) -> None:
    import matplotlib.pyplot as plt

    from ..report import save_figure, write_csv

    t = traj.t
    xv = np.linalg.norm(res.x_vel, axis=1)
    xg = np.linalg.norm(res.x_grav, axis=1)
    write_csv(
        stem.with_suffix(".csv"),
        {"t": t, "radius": res.radius, "x_vel_norm": xv, "x_grav_norm": xg},
    )
    fig, ax = plt.subplots(figsize=(7, 3.6))
    ax.plot(t, res.radius, color="0.55", lw=2.2, label="acceleration radius r*")
    ax.plot(t, xg, color="C0", lw=1.0, label="|x_grav|")
    ax.plot(t, xv, color="k", lw=1.8, label="|x_vel|")
    for i in instants:
        ax.axvline(t[i], color="C3", lw=0.8, ls=":")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("acceleration (m/s$^2$)")
    vel = "differentiated" if traj.differentiated else "given"
    ax.set_title(f"{res.robot}: capability along the trajectory (qd {vel})", fontsize=9)
    ax.set_xlim(t[0], t[-1])
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=8, loc="best")
    save_figure(fig, stem)


def _axis_names(robot) -> list[str]:
    """The world axes that make up the task vector, e.g. ["x", "z"] for --axes xz."""
    return ["xyz"[a] for a in robot.axes]


def _time_tag(t: float) -> str:
    return f"polytope_t{t:.3f}".replace(".", "p").replace("-", "m")


def _stem_name(traj, i: int, instants) -> str:
    """``polytope_t<time>``, plus the step index when two instants print the same time."""
    tag = _time_tag(traj.t[i])
    clash = sum(_time_tag(traj.t[j]) == tag for j in instants) > 1
    return f"{tag}_step{i}" if clash else tag


def _polytope_plot(robot, traj, i: int, out: Path, instants) -> str:
    import matplotlib.pyplot as plt

    from ..analysis import analyze
    from ..plotting import new_axes, plot_ellipsoid, plot_point, plot_polytope, plot_vector
    from ..report import save_figure, write_csv, write_json

    a = analyze(robot, traj.q[i], traj.qd[i])
    stem = out / _stem_name(traj, i, instants)
    names = _axis_names(robot)
    V = a.polytope.vertices
    cols = {f"vertex_{c}": V[:, j] for j, c in enumerate(names)}
    write_csv(stem.with_suffix(".csv"), cols)
    write_json(
        stem.with_suffix(".json"),
        {
            "t": float(traj.t[i]),
            "step": int(i),
            "axes": names,
            "x_vel": a.x_vel,
            "x_grav": a.x_grav,
            "polytope": {"normals": a.polytope.normals, "offsets": a.polytope.offsets},
            "ellipsoid": {
                "center": a.ellipsoid.center,
                "axes": a.ellipsoid.axes,
                "radii": a.ellipsoid.radii,
            },
            "radius": a.radius,
        },
    )
    ax = new_axes(robot.m)
    alpha = 0.2 if robot.m == 3 else 1.0  # see the ellipsoid and arrows inside in 3-D
    plot_polytope(a.polytope, ax, alpha=alpha, label="polytope (gravity + velocity)")
    if robot.m == 3:
        plot_ellipsoid(a.ellipsoid, ax, facecolor="C1", alpha=0.35)
    else:
        plot_ellipsoid(a.ellipsoid, ax)
    plot_point(np.zeros(robot.m), ax)
    plot_vector(np.zeros(robot.m), a.x_vel, ax, color="k")
    plot_vector(np.zeros(robot.m), a.x_grav, ax, color="C0")
    ax.set_title(
        f"{robot.name} at t = {traj.t[i]:g} s: r* = {a.radius:.3g} m/s$^2$\n"
        "black arrow x_vel, blue arrow x_grav, dot: zero acceleration",
        fontsize=9,
    )
    lim = np.abs(V).max() * 1.1 if V.size else 1.0
    labels = [f"{c}_dd (m/s$^2$)" for c in names]
    if robot.m == 3:
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_zlim(-lim, lim)
        ax.set_zlabel(labels[2])
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    save_figure(ax.figure, stem)
    plt.close("all")
    return stem.name + ".png"
