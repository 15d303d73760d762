"""``dynmanip velocity``: the velocity-bias map at one configuration."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from ._common import (
    CLIError,
    add_robot_arguments,
    dump_json,
    format_vector,
    robot_from_args,
    vector_arg,
)


def register(sub) -> None:
    parser = sub.add_parser(
        "velocity",
        help="how joint velocity moves the polytope: H_k, tight beta, robust radius, safe speed",
        description=(
            "At a configuration q: the matrices H_k with x_vel_k = qd^T H_k qd, the tight beta "
            "of Eq. (19) (max |x_vel| over unit qd), the velocity-bias set {x_vel : |qd| <= v}, "
            "the velocity-robust acceleration radius r*(q, v) (largest ball around zero "
            "acceleration inside the polytope for every |qd| <= v), the safe speed (largest v "
            "keeping r*(q, v) >= fraction * r*(q, 0)) and the zero speed (where r*(q, v) "
            "reaches 0).  Vectors are comma-separated; pi/2 and negative values work."
        ),
    )
    add_robot_arguments(parser)
    parser.add_argument("--q", required=True, type=vector_arg("--q"), help="joint positions")
    parser.add_argument(
        "--speed",
        type=float,
        default=1.0,
        help="joint speed bound v = |qd| for the robust radius and the bias set (1.0)",
    )
    parser.add_argument(
        "--fraction",
        type=float,
        default=0.5,
        help="fraction of the stationary radius the safe speed keeps, in (0, 1] (0.5)",
    )
    parser.add_argument(
        "--qd-limits",
        type=vector_arg("--qd-limits"),
        default=None,
        help="per-joint velocity limits; speeds are then measured as |qd / qd_limits|",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--out", default=None, help="folder for the figure (PNG + SVG) and its data (CSV)"
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..velocity_map import velocity_analysis

    if not math.isfinite(args.speed) or args.speed < 0:
        raise CLIError(f"--speed must be a finite non-negative number, got {args.speed}")
    if not (0.0 < args.fraction <= 1.0):  # also rejects nan
        raise CLIError(f"--fraction must lie in (0, 1], got {args.fraction}")
    robot = robot_from_args(args)
    if args.q.size != robot.n:
        raise CLIError(f"--q must have {robot.n} entries for {robot.name}, got {args.q.size}")
    if args.qd_limits is not None:
        if args.qd_limits.size != robot.n:
            raise CLIError(f"--qd-limits must have {robot.n} entries, got {args.qd_limits.size}")
        if np.any(args.qd_limits <= 0):
            raise CLIError(f"--qd-limits must be positive, got {args.qd_limits.tolist()}")
    if robot.m not in (2, 3):
        raise CLIError(f"velocity needs a 2- or 3-D task space, got m = {robot.m}")
    va = velocity_analysis(robot, args.q, fraction=args.fraction, qd_scale=args.qd_limits)
    files = write_figure(robot, va, args.speed, Path(args.out)) if args.out else []
    if args.json:
        out = va.to_dict(args.speed)
        if files:
            out["files"] = [str(f) for f in files]
        dump_json(out)
    else:
        print(format_velocity(va, args.speed))
        for f in files:
            print(f"wrote {f}")
    return 0


def _speed(v: float) -> str:
    return "never (no velocity shrinks the radius)" if math.isinf(v) else f"{v:9.4f}"


def format_velocity(va, speed: float) -> str:
    """A readable summary of a :class:`~dynmanip.velocity_map.VelocityAnalysis`."""
    rob, b = va.robustness, va.map.beta
    unit = "rad/s" if va.qd_scale is None else "(units of qd / qd_limits)"
    names = "xyz" if va.H.shape[0] == 3 else "xy"
    lines = [
        f"robot: {va.robot}",
        f"{'q':<26s}{format_vector(va.q)}  rad",
        f"{'x (end-effector)':<26s}{format_vector(va.x)}  m",
        f"{'x_grav':<26s}{format_vector(va.x_grav)}  m/s^2",
    ]
    if va.qd_scale is not None:
        lines.append(f"{'qd_limits':<26s}{format_vector(va.qd_scale)}  rad/s")
    lines += ["", "x_vel_k = qd^T H_k qd  (m/s^2 per (rad/s)^2):"]
    for k, Hk in enumerate(va.H):
        rows = [format_vector(r) for r in Hk]
        lines.append(f"  H_{names[k]:<22s}{rows[0]}")
        lines.extend(" " * 26 + r for r in rows[1:])
    lines += [
        "",
        f"{'tight beta (Eq. 19)':<26s}{b.beta:9.4f}  m/s^2 per (rad/s)^2  "
        f"(certified <= {b.upper:.6g})",
        f"{'  attained at unit qd':<26s}{format_vector(b.qd)}",
        f"{'  x_vel direction':<26s}{format_vector(b.direction)}",
        "largest displacement along each task axis (unit qd):",
    ]
    for k, d in enumerate(va.map.axes):
        lines.append(
            f"  +{names[k]}: {d.max:8.4f} at qd {format_vector(d.qd_max)}   "
            f"-{names[k]}: {-d.min:8.4f} at qd {format_vector(d.qd_min)}"
        )
    lines += [
        "",
        f"{'stationary radius':<26s}{rob.stationary_radius:9.4f}  m/s^2  r*(q, 0)",
        f"{'robust radius':<26s}{rob.radius(speed):9.4f}  m/s^2  r*(q, v) for every "
        f"|qd| <= {speed:g} {unit}",
        f"{'  at |qd| exactly v':<26s}{rob.radius_at_speed(speed):9.4f}  m/s^2",
        f"{'safe speed':<26s}{_speed(rob.safe_speed)}  {unit}  "
        f"(r* >= {rob.fraction:g} x stationary)",
        f"{'zero speed':<26s}{_speed(rob.zero_speed)}  {unit}  (r* reaches 0)",
    ]
    return "\n".join(lines)


def write_figure(robot, va, speed: float, out: Path) -> list[Path]:
    """The velocity manipulability picture and the r*(q, v) curve, with CSVs beside them."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..report import save_figure, write_csv
    from ..velocity_map import plot_robust_radius, plot_velocity_manipulability

    out.mkdir(parents=True, exist_ok=True)
    m = va.H.shape[0]
    proj = "3d" if m == 3 else None
    unit = "rad/s" if va.qd_scale is None else "scaled units"
    fig = plt.figure(figsize=(17, 5.8))
    grid = fig.add_gridspec(1, 3, width_ratios=[1.15, 1.0, 1.0], wspace=0.3)
    ax1 = fig.add_subplot(grid[0], projection=proj)
    plot_velocity_manipulability(va, speed, ax1)
    ax1.set_title(f"(a) polytope at rest and what |qd| <= {speed:g} {unit} does to it")
    ax2 = fig.add_subplot(grid[1], projection=proj)
    plot_bias_set_panel(va, ax2)
    ax2.set_title("(b) velocity-bias set {x_vel : |qd| <= 1}")
    for ax in (ax1, ax2):
        ax.set_xlabel("x acceleration (m/s$^2$)")
        ax.set_ylabel("y acceleration (m/s$^2$)")
        if m == 3:
            ax.set_zlabel("z acceleration (m/s$^2$)")
        else:
            ax.set_aspect("equal")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=2, fontsize=8)
    ax3 = fig.add_subplot(grid[2])
    plot_robust_radius(va.robustness, ax3)
    ax3.axvline(speed, color="0.5", lw=0.8, ls="-.")
    ax3.set_title(f"(c) velocity-robust acceleration radius, {va.robot}")
    ax3.legend(loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=2, fontsize=8)
    files = save_figure(fig, out / "velocity")
    S = va.bias_set(speed)
    cols = {f"boundary_{'xyz'[k]}": S.boundary[:, k] for k in range(m)}
    cols.update({f"direction_{'xyz'[k]}": S.directions[:, k] for k in range(m)})
    cols["support"] = S.support
    files.append(write_csv(out / "velocity_bias_set.csv", cols))
    rob = va.robustness
    vz = rob.zero_speed
    v = np.linspace(0.0, 1.25 * vz if math.isfinite(vz) and vz > 0 else 5.0, 201)
    files.append(
        write_csv(
            out / "velocity_radius.csv",
            {"speed": v, "robust_radius": rob.radius(v), "radius_at_speed": rob.radius_at_speed(v)},
        )
    )
    return files


def plot_bias_set_panel(va, ax):
    """The unit-speed velocity-bias set with the tight-beta circle and its maximiser."""
    from ..plotting import plot_point, plot_vector
    from ..velocity_map import plot_velocity_bias_set

    b = va.map.beta
    plot_velocity_bias_set(va.bias_set(1.0), ax, label="{x_vel(qd) : |qd| <= 1}")
    x_star = b.beta * b.direction
    if va.H.shape[0] == 2:
        t = np.linspace(0, 2 * np.pi, 361)
        circle = b.beta * np.column_stack([np.cos(t), np.sin(t)])
        ax.plot(*circle.T, ":", color="k", lw=1, label=f"|x_vel| = beta = {b.beta:.4g}")
        plot_vector(np.zeros(2), x_star, ax, color="k")
    plot_point(np.zeros(va.H.shape[0]), ax, facecolor="k", size=5)
    plot_point(x_star, ax, facecolor="white", edgecolor="k", size=6, label="max |x_vel|")
    return ax
