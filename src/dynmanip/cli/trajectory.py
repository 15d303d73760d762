"""``dynmanip trajectory``: the capability along a joint trajectory read from a CSV file."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from ._common import (
    CLIError,
    OutputDir,
    add_quiet_argument,
    add_robot_arguments,
    option_names,
    progress_bar,
    robot_from_args,
    vector_arg,
)
from ._units import radius_unit, task_units

__all__ = ["register", "run"]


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
        help="times (s) at which to draw the polytope (default: start, middle, end; at most 100)",
    )
    parser.add_argument(
        "--direction",
        type=vector_arg("--direction"),
        default=None,
        help="task-space direction for the directional capability",
    )
    add_quiet_argument(parser)
    parser.set_defaults(func=run, options=option_names(parser))


def run(args: argparse.Namespace) -> int:
    from .._validation import MAX_INSTANTS, check_count
    from ..robot import require_radius
    from ..states import States, analyze_along

    robot = robot_from_args(args)
    if robot.m not in (2, 3):
        raise CLIError(
            f"trajectory draws 2-D or 3-D polytopes; the task space here has {robot.m} "
            "components (use --axes with two or three of x, y, z, rx, ry, rz)"
        )
    require_radius(robot, "trajectory")  # its figure and CSV follow r* along the motion
    if args.instants is not None:
        check_count(
            "instants", args.instants.size, maximum=MAX_INSTANTS, why="a figure and four files each"
        )
    out = OutputDir(args.out)  # checked now, made only when there is something to write
    states = States.read_csv(args.input, robot.n)
    instants = _instant_indices(states.t, args.instants)
    N = len(states)
    with progress_bar(args, total=N, unit="step") as bar:
        res = analyze_along(
            robot, states, direction=args.direction, chunk_size=1024, progress=bar.update
        )
    with out:  # a failure while writing removes the folder this run made
        summary, drawn, source = _write(out.make(), args, robot, states, res, instants)
    print(f"robot: {robot.name}  steps: {N}  duration: {summary['duration']:g} s")
    print(f"joint velocities: {source}")
    unit, acc = radius_unit(robot), task_units(robot.task_axes)[0]
    print(
        f"r*: min {summary['radius_min']:.4f} {unit} at t = {summary['radius_min_t']:g} s, "
        f"max {summary['radius_max']:.4f}; r* = 0 at {summary['steps_with_zero_radius']} steps"
    )
    print(
        f"max |x_vel| {summary['x_vel_norm_max']:.4f} {acc}, "
        f"max |x_grav| {summary['x_grav_norm_max']:.4f} {acc}"
    )
    print(f"wrote {out.path}/results.csv, capability_vs_time.png|svg|csv, {', '.join(drawn)}")
    return 0


def _write(folder: Path, args, robot, states, res, instants) -> tuple[dict, list[str], str]:
    """results.csv, the plots over time, the polytopes at the instants and summary.json."""
    from ..analysis import analyze
    from ..plotting import capability_vs_time_figure, polytope_figure
    from ..report import save_figure, write_csv, write_json

    N = len(states)
    names = list(robot.task_axes)
    write_csv(folder / "results.csv", {"t": states.t, **res.columns(axis_names=names)})
    differentiated = states.qd_source == "differentiated"
    how = "differentiated" if differentiated else "given"
    title = f"{res.robot}: capability along the trajectory (qd {how})"
    stem = folder / "capability_vs_time"
    write_csv(
        stem.with_suffix(".csv"),
        {
            "t": states.t,
            "radius": res.radius,
            "x_vel_norm": np.linalg.norm(res.x_vel, axis=1),
            "x_grav_norm": np.linalg.norm(res.x_grav, axis=1),
        },
    )
    save_figure(capability_vs_time_figure(states.t, res, instants=instants, title=title), stem)
    drawn = []
    for i in instants:
        a = analyze(robot, states.q[i], states.qd[i])
        stem = folder / _stem_name(states, i, instants)
        V = a.polytope.vertices
        write_csv(stem.with_suffix(".csv"), {f"vertex_{c}": V[:, j] for j, c in enumerate(names)})
        write_json(
            stem.with_suffix(".json"),
            {
                "t": float(states.t[i]),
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
        title = f"{robot.name} at t = {states.t[i]:g} s: r* = {a.radius:.3g} m/s$^2$"
        save_figure(polytope_figure(a, names, title=title), stem)
        drawn.append(stem.name + ".png")
    source = "differentiated from q (np.gradient over t)" if differentiated else "read"
    summary = {
        "robot": robot.name,
        "input": str(args.input),
        "steps": int(N),
        "duration": float(states.t[-1] - states.t[0]),
        "qd": source,
        "radius_min": float(res.radius.min()),
        "radius_min_t": float(states.t[int(np.argmin(res.radius))]),
        "radius_max": float(res.radius.max()),
        "steps_with_zero_radius": int(np.sum(res.radius <= 0)),
        "x_vel_norm_max": float(np.linalg.norm(res.x_vel, axis=1).max()),
        "x_grav_norm_max": float(np.linalg.norm(res.x_grav, axis=1).max()),
        "polytopes_at": [float(states.t[i]) for i in instants],
    }
    write_json(folder / "summary.json", summary)
    return summary, drawn, source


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


def _time_tag(t: float) -> str:
    return f"polytope_t{t:.3f}".replace(".", "p").replace("-", "m")


def _stem_name(traj, i: int, instants) -> str:
    """``polytope_t<time>``, plus the step index when two instants print the same time."""
    tag = _time_tag(traj.t[i])
    clash = sum(_time_tag(traj.t[j]) == tag for j in instants) > 1
    return f"{tag}_step{i}" if clash else tag
