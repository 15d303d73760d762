"""``dynmanip posture``: the best posture along a self-motion for a directional objective."""

from __future__ import annotations

import argparse

import numpy as np

from ._common import (
    CLIError,
    add_robot_arguments,
    count_arg,
    dump_json,
    format_vector,
    number_arg,
    option_names,
    robot_from_args,
    vector_arg,
)


def register(sub) -> None:
    parser = sub.add_parser(
        "posture",
        help="best static and moving posture along the self-motion of a redundant arm",
        description=(
            "Hold the end-effector where --q puts it, move along the self-motion (the "
            "configurations that keep it there) and find the posture with the largest "
            "acceleration along --direction, evaluated stationary (polytope corrected for "
            "gravity) and moving (corrected for velocity and gravity, with the self-motion "
            "velocity that drives --drive-joint at --speed).  A planar three-link arm uses the "
            "closed-form self-motion, sampled in joint 1; any other arm with one degree of "
            "redundancy (e.g. --urdf with a 3-D task and 4 joints) is traced by numerical "
            "continuation."
        ),
    )
    add_robot_arguments(parser)
    parser.add_argument(
        "--q",
        required=True,
        type=vector_arg("--q"),
        help="start configuration, rad, comma-separated; pi/2 works",
    )
    parser.add_argument(
        "--direction",
        required=True,
        type=vector_arg("--direction"),
        help="task-space direction of the objective, e.g. -1,0 (leftward)",
    )
    parser.add_argument(
        "--drive-joint",
        type=count_arg("--drive-joint"),
        default=1,
        help="joint (1-based; the Python API's drive= counts from 0) that drives the "
        "self-motion (default: 1)",
    )
    parser.add_argument(
        "--speed",
        type=number_arg("--speed"),
        default=1.0,
        help="speed of the drive joint, rad/s (default: 1)",
    )
    parser.add_argument(
        "--points",
        type=count_arg("--points"),
        default=800,
        help="closed form: joint-1 samples per branch, ends excluded (default: 800, at most "
        "100000)",
    )
    parser.add_argument(
        "--branch",
        choices=("start", "other", "both"),
        default="both",
        help=(
            "closed form: the whole self-motion loop (default, as the numerical continuation "
            "traces it for other arms), the start's elbow branch only (the paper's Figure 4), "
            "or the other branch"
        ),
    )
    parser.add_argument(
        "--step",
        type=number_arg("--step"),
        default=0.02,
        help="continuation: step along the self-motion in joint space, rad (default: 0.02)",
    )
    parser.add_argument(
        "--max-points",
        type=count_arg("--max-points"),
        default=5000,
        help="continuation: largest number of points traced (default: 5000, at most 100000)",
    )
    parser.add_argument(
        "--range",
        type=vector_arg("--range"),
        default=None,
        metavar="LO,HI",
        help="search only where the drive joint is within [LO, HI] rad",
    )
    parser.add_argument(
        "--no-refine",
        action="store_true",
        help="report the best samples without refining between their neighbours",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(
        func=run,
        options=option_names(parser, q0="--q"),
    )


def _check_args(args: argparse.Namespace, robot) -> int:
    """Checks of the CLI's own options (--drive-joint is 1-based); returns the 0-based drive."""
    n = robot.n
    if not 1 <= args.drive_joint <= n:
        raise CLIError(f"--drive-joint must be a joint number in 1..{n}, got {args.drive_joint}")
    if n - robot.m < 1:
        raise CLIError(
            f"{robot.name} has no redundancy (n = {n} joints for an m = {robot.m} task): there "
            "is no self-motion to search"
        )
    if args.range is not None and (args.range.size != 2 or args.range[0] >= args.range[1]):
        raise CLIError(f"--range must be LO,HI with LO < HI, got {args.range.tolist()}")
    return args.drive_joint - 1


def run(args: argparse.Namespace) -> int:
    from .._validation import check_direction, check_joint_vector, check_number
    from ..redundancy import posture_search, self_motion, self_motion_velocity

    robot = robot_from_args(args)
    q0 = check_joint_vector("q0", args.q, robot)
    direction = check_direction("direction", args.direction, robot.m)
    check_number("speed", args.speed)
    drive = _check_args(args, robot)
    # A singular start, or a drive joint the self-motion turns back in, fails here.
    self_motion_velocity(robot.jacobian(q0), drive, args.speed)
    curve = self_motion(
        robot,
        q0,
        drive=drive,
        points=args.points,
        branch=args.branch,
        step=args.step,
        max_points=args.max_points,
    )
    info = curve.describe()
    qs, refine = curve.q, not args.no_refine
    if args.range is not None:
        try:
            qs, one_piece = curve.within(drive, *args.range)
        except ValueError as exc:
            raise CLIError(f"--range: {exc}") from None
        # Refining between the ends of two pieces would interpolate across a gap.
        if refine and not one_piece:
            refine = False
            info["note"] = "--range splits the self-motion into pieces: samples not refined"
    search = posture_search(
        robot, qs, direction, drive=drive, speed=args.speed, x=curve.x, refine=refine
    )
    out = {
        "robot": robot.name,
        **info,
        "q0": q0.tolist(),
        "drive_joint": drive + 1,
        **{k: v for k, v in search.to_dict().items() if k != "drive"},
    }
    if args.json:
        dump_json(out)
    else:
        print(format_posture(out))
    return 0


def _vec(v) -> str:
    return format_vector(v, width=8, sep=" ")


def _num(v) -> str:
    return "   misses" if v is None or not np.isfinite(v) else f"{v:9.2f}"


def format_posture(out: dict) -> str:
    """The text printed by ``dynmanip posture`` (without ``--json``)."""
    lines = [f"robot: {out['robot']}"]
    lines.append(f"end-effector held at {_vec(out['x'])} m; direction {_vec(out['direction'])}")
    if out["method"] == "closed-form":
        lo, hi = out["q1_range"]
        lines.append(
            f"self-motion: closed form, branch {out['branch']}, q1 in [{lo:.4f}, {hi:.4f}] rad "
            f"({out['q1_ends'][0]} / {out['q1_ends'][1]} ends), {out['points']} points"
        )
    else:
        shape = "closed loop" if out["closed"] else f"open, ends: {', '.join(out['ends'])}"
        lines.append(
            f"self-motion: numerical continuation, step {out['step']:g} rad, "
            f"{out['points']} points ({shape})"
        )
    lines.append(
        f"moving: joint {out['drive_joint']} at {out['speed']:g} rad/s, the others following "
        "the self-motion"
    )
    lines.append("")
    width = max(len(_vec(out["q0"])), 10)
    lines.append(f"{'':22s}{'q (rad)':<{width}s}  {'stationary':>10s} {'moving':>9s}  m/s^2")
    rows = (
        ("best static posture", "static_best_q", "static_best_accel", "moving_at_static_best"),
        ("best moving posture", "moving_best_q", "static_at_moving_best", "moving_best_accel"),
    )
    for label, qkey, st, mv in rows:
        if out[qkey] is None:
            lines.append(f"{label:22s}the line along the direction misses every polytope")
            continue
        lines.append(
            f"{label:22s}{_vec(out[qkey]):<{width}s}  {_num(out[st]):>10s} {_num(out[mv]):>9s}"
        )
    if out.get("note"):
        lines.append(f"note: {out['note']}")
    ratio = out.get("ratio")
    if ratio is not None and np.isfinite(ratio):
        lines.append(f"moving optimum / static optimum: {ratio:.2f}")
    margin = out.get("moving_best_margin")
    if margin is not None and np.isfinite(margin) and margin < 0:
        lines.append(
            f"note: at the best moving posture zero acceleration lies outside the moving "
            f"polytope (margin {margin:.1f} m/s^2): no admissible torque holds the "
            "end-effector still at this speed."
        )
    return "\n".join(lines)
