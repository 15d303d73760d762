"""``dynmanip posture``: the best posture along a self-motion for a directional objective."""

from __future__ import annotations

import argparse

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
        "--q", required=True, type=vector_arg("--q"), help="start configuration (rad)"
    )
    parser.add_argument(
        "--direction",
        required=True,
        type=vector_arg("--direction"),
        help="task-space direction of the objective, e.g. -1,0 (leftward)",
    )
    parser.add_argument(
        "--drive-joint",
        type=int,
        default=1,
        help="joint (1-based) that drives the self-motion (default: 1)",
    )
    parser.add_argument(
        "--speed", type=float, default=1.0, help="speed of the drive joint, rad/s (default: 1)"
    )
    parser.add_argument(
        "--points",
        type=int,
        default=800,
        help="closed form: joint-1 samples per branch, ends excluded (default: 800)",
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
        type=float,
        default=0.02,
        help="continuation: step along the self-motion in joint space, rad (default: 0.02)",
    )
    parser.add_argument(
        "--max-points",
        type=int,
        default=5000,
        help="continuation: largest number of points traced (default: 5000)",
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
    parser.set_defaults(func=run)


def _check_args(args: argparse.Namespace, robot) -> tuple[np.ndarray, np.ndarray, int]:
    n, m = robot.n, robot.m
    if args.q.size != n:
        raise CLIError(f"--q must have {n} entries for {robot.name}, got {args.q.size}")
    if args.direction.size != m:
        raise CLIError(
            f"--direction must have {m} entries (the task dimension), got {args.direction.size}"
        )
    if np.linalg.norm(args.direction) <= 1e-12:
        raise CLIError(f"--direction must be a non-zero vector, got {args.direction.tolist()}")
    if not 1 <= args.drive_joint <= n:
        raise CLIError(f"--drive-joint must be a joint number in 1..{n}, got {args.drive_joint}")
    if not np.isfinite(args.speed):
        raise CLIError(f"--speed must be a finite number, got {args.speed}")
    if n - m < 1:
        raise CLIError(
            f"{robot.name} has no redundancy (n = {n} joints for an m = {m} task): there is no "
            "self-motion to search"
        )
    if args.points < 1:
        raise CLIError(f"--points must be a positive integer, got {args.points}")
    if args.range is not None and (args.range.size != 2 or args.range[0] >= args.range[1]):
        raise CLIError(f"--range must be LO,HI with LO < HI, got {args.range.tolist()}")
    return args.q, args.direction, args.drive_joint - 1


def _within(qs: np.ndarray, drive: int, rng) -> np.ndarray:
    """The samples with the drive joint in ``rng``; raises if none."""
    if rng is None:
        return qs
    keep = (qs[:, drive] >= rng[0]) & (qs[:, drive] <= rng[1])
    if not keep.any():
        raise CLIError(
            f"no configuration of the self-motion has joint {drive + 1} within --range "
            f"{rng.tolist()}"
        )
    return qs[keep]


def _is_one_piece(qs: np.ndarray, kept: np.ndarray) -> bool:
    """Whether ``kept`` is one contiguous run of the curve ``qs`` (refinement needs neighbours)."""
    if kept.shape[0] == qs.shape[0]:
        return True
    steps = np.linalg.norm(np.diff(kept, axis=0), axis=1)
    typical = np.median(np.linalg.norm(np.diff(qs, axis=0), axis=1))
    return bool(np.all(steps <= 3.0 * typical))


def _closed_form(robot, q0, drive, args) -> tuple[np.ndarray, dict]:
    from ..redundancy import planar3_self_motion

    sm = planar3_self_motion(robot.lengths, q0)
    q1 = sm.grid(args.points)
    other = -sm.elbow
    if args.branch == "start":
        qs = sm.configurations(q1)
    elif args.branch == "other":
        qs = sm.configurations(q1, other)
    else:  # the loop: up the start's branch, back along the other
        qs = np.vstack([sm.configurations(q1), sm.configurations(q1[::-1], other)])
    sign = {1: "q3 > 0", -1: "q3 < 0"}
    branch = {
        "start": f"{sign[sm.elbow]} (the start's)",
        "other": sign[other],
        "both": "both (the whole loop)",
    }[args.branch]
    info = {
        "method": "closed-form",
        "branch": branch,
        "q1_range": [sm.q1_min, sm.q1_max],
        "q1_ends": list(sm.ends),
    }
    info["_all"] = qs
    return _within(qs, drive, args.range), info


def _continuation(robot, q0, drive, args) -> tuple[np.ndarray, dict]:
    from ..redundancy import trace_self_motion

    if robot.n - robot.m != 1:
        raise CLIError(
            f"{robot.name} has {robot.n - robot.m} degrees of redundancy (n = {robot.n}, m = "
            f"{robot.m}); the self-motion search needs exactly one (numerical continuation "
            "traces a curve)"
        )
    if not (np.isfinite(args.step) and args.step > 0):
        raise CLIError(f"--step must be a positive number (rad), got {args.step}")
    if args.max_points < 2:
        raise CLIError(f"--max-points must be at least 2, got {args.max_points}")
    curve = trace_self_motion(robot, q0, step=args.step, max_points=args.max_points, drive=drive)
    info = {
        "method": "continuation",
        "closed": curve.closed,
        "ends": list(curve.ends),
        "step": args.step,
        "max_position_error": float(curve.position_error.max()),
    }
    info["_all"] = curve.q
    return _within(curve.q, drive, args.range), info


def run(args: argparse.Namespace) -> int:
    from ..redundancy import posture_search, self_motion_velocity

    robot = robot_from_args(args)
    q0, direction, drive = _check_args(args, robot)
    # A singular start, or a drive joint the self-motion turns back in, fails here.
    self_motion_velocity(robot.jacobian(q0), drive, args.speed)
    planar3 = bool(getattr(robot, "planar", False)) and robot.n == 3 and robot.m == 2
    qs, info = (_closed_form if planar3 else _continuation)(robot, q0, drive, args)
    # --range may cut the loop into pieces; refining between the ends of two pieces would
    # interpolate across a gap, so refinement is then switched off (and said).
    refine = not args.no_refine
    if refine and args.range is not None and not _is_one_piece(info.pop("_all"), qs):
        refine = False
        info["note"] = "--range splits the self-motion into pieces: samples not refined"
    info.pop("_all", None)
    x0 = robot.position(q0)
    search = posture_search(
        robot, qs, direction, drive=drive, speed=args.speed, x=x0, refine=refine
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
