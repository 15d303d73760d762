"""``dynmanip analyze``: the capability analysis at one state."""

from __future__ import annotations

import argparse

from ._common import (
    add_robot_arguments,
    dump_json,
    format_vector,
    option_names,
    robot_from_args,
    vector_arg,
)
from ._units import describe_task, task_units


def register(sub) -> None:
    parser = sub.add_parser(
        "analyze",
        help="acceleration polytope, ellipsoids and radius at one state (q, qd)",
        description=(
            "Compute M, C, G, J, J_dot qd, the biases x_vel and x_grav, the acceleration "
            "polytope, the weighted dynamic manipulability ellipsoids and the acceleration "
            "radius at a state.  Vectors are comma-separated; negative values and pi/2 work "
            "(--q -pi/2,0.5,0)."
        ),
    )
    add_robot_arguments(parser)
    parser.add_argument(
        "--q",
        required=True,
        type=vector_arg("--q"),
        help="joint positions, rad (m for prismatic joints), comma-separated; pi/2 works",
    )
    parser.add_argument(
        "--qd",
        type=vector_arg("--qd"),
        default=None,
        help="joint velocities, rad/s (m/s for prismatic joints; default: zero)",
    )
    parser.add_argument(
        "--direction",
        type=vector_arg("--direction"),
        default=None,
        help="task-space direction for the directional capability, e.g. -1,0",
    )
    parser.add_argument(
        "--vertices",
        action="store_true",
        help="also enumerate the polytope's vertices for tasks of 4 to 6 components "
        "(always done for 1 to 3)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(func=run, options=option_names(parser))


def run(args: argparse.Namespace) -> int:
    from ..analysis import analyze

    robot = robot_from_args(args)
    result = analyze(robot, args.q, args.qd, direction=args.direction)
    vertices = True if args.vertices else None
    if args.json:
        dump_json(result.to_dict(vertices=vertices))
    else:
        print(format_analysis(result, vertices=vertices))
    return 0


def format_analysis(result, *, vertices: bool | None = None) -> str:
    """A readable multi-line table of a :class:`~dynmanip.analysis.CapabilityAnalysis`.

    ``vertices`` as for :meth:`~dynmanip.analysis.CapabilityAnalysis.to_dict`.
    """
    t = result.terms
    acc, pos = task_units(result.task_axes)
    lines = [f"robot: {result.robot}"]
    if result.task_axes:
        lines.append(f"task: {describe_task(result.task_axes)}")
    lines.append("")

    def block(label: str, value, unit: str = "") -> None:
        text = format_vector(value).splitlines()
        head = f"{label:<22s}"
        lines.append(f"{head}{text[0]}  {unit}".rstrip())
        lines.extend(" " * 22 + row for row in text[1:])

    block("q", t.q, "rad")
    block("qd", t.qd, "rad/s")
    block("x (end-effector)", t.x, pos)
    block("M", t.M, "kg m^2")
    block("C", t.C, "N m")
    block("G", t.G, "N m")
    if result.tau_min is not None:  # the box at this qd (motor torque-speed lines)
        block("tau_min at qd", result.tau_min, "N m")
        block("tau_max at qd", result.tau_max, "N m")
    block("J", t.J, pos)
    block("J qd", t.J @ t.qd, pos + "/s" if "|" not in pos else "m/s | rad/s")
    block("J_dot qd", t.jdot_qdot, acc)
    block("x_vel", result.x_vel, acc)
    block("x_grav", result.x_grav, acc)
    if result.x_fric is not None and result.x_fric.any():
        block("x_fric", result.x_fric, acc)
    block("x_bias", result.x_bias, acc)
    P = result.polytope
    m = P.center.shape[0]
    listed = m <= 3 if vertices is None else vertices
    lines.append("")
    count = f"{P.vertices.shape[0]} vertices" if listed else "vertices not enumerated"
    lines.append(f"acceleration polytope: {count}, {P.normals.shape[0]} facets, rank {P.rank}")
    block("  centroid", P.centroid, acc)
    if listed:
        block("  vertices", P.vertices, acc)
    e = result.ellipsoid
    lines.append("weighted dynamic manipulability ellipsoid (gravity + velocity):")
    block("  center", e.center, acc)
    block("  radii", e.radii, acc)
    block("  axes (rows)", e.axes)
    g = result.ellipsoid_gravity_only
    lines.append("ellipsoid with gravity only:")
    block("  center", g.center, acc)
    block("  radii", g.radii, acc)
    lines.append("")
    if result.radius_undefined is not None:
        lines.append(f"{'acceleration radius r*':<22s} undefined: {result.radius_undefined}")
    else:
        unit = "weighted units" if result.task_scale is not None else acc
        lines.append(f"{'acceleration radius r*':<22s}{result.radius:9.4f}  {unit}")
        lines.append(f"{'signed margin':<22s}{result.margin:9.4f}  {unit}")
    if result.directional is not None:
        d = result.directional
        value = "line misses the polytope" if d.max is None else f"{d.max:9.4f}  {acc}"
        lines.append(f"{'max along ' + format_vector(d.direction):<22s} {value}")
    if not result.qd_within_limits:
        joints = ", ".join(str(j + 1) for j in result.over_speed_joints)
        lines += ["", f"FLAGGED: qd is beyond the speed limits of joint(s) {joints} (from 1)"]
    return "\n".join(lines)
