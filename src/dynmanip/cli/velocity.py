"""``dynmanip velocity``: the velocity-bias map at one configuration."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from ._common import (
    OutputDir,
    add_robot_arguments,
    dump_json,
    format_vector,
    number_arg,
    option_names,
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
    add_robot_arguments(parser, qd_limits=False)  # its --qd-limits scales the speeds
    parser.add_argument(
        "--q",
        required=True,
        type=vector_arg("--q"),
        help="joint positions, rad (m for prismatic joints), comma-separated; pi/2 works",
    )
    parser.add_argument(
        "--speed",
        type=number_arg("--speed"),
        default=1.0,
        help="joint speed bound v = |qd|, rad/s, for the robust radius and the bias set (1.0)",
    )
    parser.add_argument(
        "--fraction",
        type=number_arg("--fraction"),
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
    parser.set_defaults(func=run, options=option_names(parser, qd_scale="--qd-limits"))


def run(args: argparse.Namespace) -> int:
    from .._validation import check_number
    from ..velocity_map import velocity_analysis

    speed = check_number("speed", args.speed, minimum=0, unit="rad/s")  # before any output
    out = OutputDir(args.out) if args.out else None  # checked now, made when written to
    robot = robot_from_args(args)
    va = velocity_analysis(robot, args.q, fraction=args.fraction, qd_scale=args.qd_limits)
    files = []
    if out is not None:
        with out:  # a failure while writing removes the folder this run made
            files = write_figure(va, speed, out.path)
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
    act = va.robustness_actuators
    if act is not None and act is not rob:  # real actuators: both, side by side
        lines += [
            "with the actuators (motor torque-speed lines, friction; a certified bound):",
            f"{'  robust radius':<26s}{act.radius(speed):9.4f}  m/s^2  for every "
            f"|qd| <= {speed:g} {unit}",
            f"{'  safe speed':<26s}{_speed(act.safe_speed)}  {unit}",
            f"{'  zero speed':<26s}{_speed(act.zero_speed)}  {unit}",
            f"{'  empty speed':<26s}{_speed(act.empty_speed)}  {unit}  (a motor has no torque)",
        ]
    return "\n".join(lines)


def write_figure(va, speed: float, out: Path) -> list[Path]:
    """The velocity manipulability picture and the r*(q, v) curve, with CSVs beside them."""
    from ..plotting import velocity_figure
    from ..report import save_figure, write_csv

    S = va.bias_set(speed)  # checks the speed and the task dimension before writing
    m = va.H.shape[0]
    fig = velocity_figure(va, speed)
    out.mkdir(parents=True, exist_ok=True)
    files = save_figure(fig, out / "velocity")
    cols = {f"boundary_{'xyz'[k]}": S.boundary[:, k] for k in range(m)}
    cols.update({f"direction_{'xyz'[k]}": S.directions[:, k] for k in range(m)})
    cols["support"] = S.support
    files.append(write_csv(out / "velocity_bias_set.csv", cols))
    rob = va.robustness
    vz = rob.zero_speed
    v = np.linspace(0.0, 1.25 * vz if math.isfinite(vz) and vz > 0 else 5.0, 201)
    cols = {"speed": v, "robust_radius": rob.radius(v), "radius_at_speed": rob.radius_at_speed(v)}
    if va.robustness_actuators is not None:
        cols["robust_radius_actuators"] = va.robustness_actuators.radius(v)
    files.append(write_csv(out / "velocity_radius.csv", cols))
    return files
