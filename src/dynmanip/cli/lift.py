"""``dynmanip lift``: learn a switching-PD policy that raises a payload (case study C)."""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import shlex

from ..actuators import FIELDS as ACTUATOR_FIELDS
from ._common import (
    CLIError,
    OutputDir,
    add_actuator_arguments,
    add_quiet_argument,
    count_arg,
    number_arg,
    option_names,
    show_progress,
    with_actuators_from_args,
)


def register(sub) -> None:
    from ..lift import METHODS

    parser = sub.add_parser(
        "lift",
        help="learn, from scratch, a policy that swings a payload up (case study C)",
        description=(
            "Direct policy search for a switching-PD controller that raises the chiacchio3 arm "
            "with a point payload from hanging straight down, q = [-pi/2, 0, 0], to straight "
            "up, q = [pi/2, 0, 0], and holds it there.  Writes OUT/policy.json with the policy, "
            "the seed, this command line, the search budget, the cost and whether it meets the "
            "success criterion, and OUT/learning_curve.csv.  Ctrl-C stops the search and still "
            "writes the best policy found so far (exit status 130)."
        ),
    )
    parser.add_argument(
        "--payload", type=number_arg("--payload"), default=6.5, help="payload at the tip, kg (6.5)"
    )
    parser.add_argument("--robot", default="chiacchio3", help="a named planar robot (chiacchio3)")
    parser.add_argument(
        "--seed", type=count_arg("--seed"), default=0, help="seed of the search (0)"
    )
    parser.add_argument("--out", default=None, help="output folder (required unless --check)")
    parser.add_argument(
        "--check",
        metavar="POLICY",
        default=None,
        help="no learning: simulate an existing policy file and print its cost and success",
    )
    parser.add_argument(
        "--budget",
        type=count_arg("--budget"),
        default=4000,
        help="largest number of rollouts to spend (4000; the search stops earlier once it has "
        "met the criterion and polished the policy; rounded up to whole generations; at most "
        "1000000)",
    )
    parser.add_argument(
        "--workers",
        type=count_arg("--workers"),
        default=None,
        help="processes for the rollouts (default: the number of cores; at most 256)",
    )
    parser.add_argument("--method", choices=METHODS, default="cmaes", help="search method (cmaes)")
    # the simulation saturates at the motors' torque-speed lines and feels the friction
    add_actuator_arguments(parser.add_argument_group("actuators of the simulated arm"))
    add_quiet_argument(parser)
    parser.set_defaults(func=run, options=option_names(parser))


def run(args: argparse.Namespace) -> int:
    from .. import __version__
    from .._validation import MAX_WORKERS
    from ..lift import LiftTask, check_search_size, policy_search, static_limits
    from ..report import write_csv
    from ..robot import load_robot

    if not math.isfinite(args.payload) or args.payload < 0:
        raise CLIError(f"--payload must be a finite non-negative mass in kg, got {args.payload}")
    if args.budget < 1:
        raise CLIError(f"--budget must be a positive number of rollouts, got {args.budget}")
    workers = args.workers if args.workers is not None else min(os.cpu_count() or 1, MAX_WORKERS)
    if workers < 1:
        raise CLIError(f"--workers must be at least 1, got {workers}")
    check_search_size(args.budget, workers)  # before the output folder is made
    if args.seed < 0:
        raise CLIError(f"--seed must be a non-negative integer, got {args.seed}")
    robot = with_actuators_from_args(load_robot(args.robot, payload=args.payload), args)
    task = LiftTask(robot)
    if args.check is not None:
        return _check(args.check, task)
    if args.out is None:
        raise CLIError("--out DIR is required (or use --check POLICY)")
    out = OutputDir(args.out)  # checked now; made after the search, when there is a policy
    result = policy_search(
        task,
        budget=args.budget,
        seed=args.seed,
        method=args.method,
        workers=workers,
        progress=show_progress(args),
    )
    command = _reconstruct(args)
    report = result.success
    meta = {
        "robot": robot.name,
        "payload_kg": args.payload,
        "task": task.describe(),
        "learning": {
            "method": result.method,
            "seed": result.seed,
            "budget": args.budget,
            "evaluations": result.evaluations,
            "first_success_at": result.first_success,
            "interrupted": result.interrupted,
            "restarts": result.restarts,
            "curriculum_kg": list(result.curriculum),
            "lifted_kg": list(result.lifted),
            "workers": workers,
            "wall_time_s": round(result.wall_time, 1),
            "command": command,
            "dynmanip_version": __version__,
        },
        "cost": result.cost,
        "success": report.success,
        "hold_max_angle_error_deg": math.degrees(report.max_angle_error),
        "hold_max_speed_rad_s": report.max_speed,
        "time_upright_s": report.time_upright,
    }
    policy = dataclasses.replace(result.policy, metadata=meta)
    with out:  # a failure while writing removes the folder this run made
        path = policy.to_json(out.make() / "policy.json")
        gens = range(1, len(result.history) + 1)
        write_csv(
            out.path / "learning_curve.csv",
            {
                "generation": list(gens),
                "payload_kg": result.stage_payloads,
                "best_cost": result.history,
                "rollouts": result.history_rollouts,
            },
        )
    verdict = "meets" if report.success else "does NOT meet"
    stopped = " (interrupted: the best policy so far)" if result.interrupted else ""
    print(
        f"cost {result.cost:.4f} after {result.evaluations} rollouts in {result.wall_time:.0f} s"
        f"{stopped}; {verdict} the success criterion "
        f"(max error {math.degrees(report.max_angle_error):.2f} deg, max speed "
        f"{report.max_speed:.3f} rad/s over the last {task.hold:g} s) -> {path}"
    )
    if not report.success:
        lighter = [p for p in result.lifted if p < args.payload]
        heaviest = f"; the heaviest payload lifted was {max(lighter):g} kg" if lighter else ""
        print(
            f"no policy found that lifts {args.payload:g} kg within {args.budget} rollouts"
            f"{heaviest}: {static_limits(task).describe()} (try another --seed or a larger "
            "--budget)"
        )
    return 130 if result.interrupted else 0


def _check(path: str, task) -> int:
    from ..lift import SwitchingPDPolicy, lift_cost, lift_success, rollout

    policy = SwitchingPDPolicy.from_json(path)
    if policy.n != task.robot.n:
        raise CLIError(
            f"{path}: policy has {policy.n} joints, {task.robot.name} has {task.robot.n}"
        )
    traj = rollout(policy, task, kinematics=False)
    report = lift_success(traj, task)
    verdict = "meets" if report.success else "does NOT meet"
    print(
        f"cost {lift_cost(traj, task):.4f}; {verdict} the success criterion "
        f"(hold window: max error {math.degrees(report.max_angle_error):.2f} deg, "
        f"max speed {report.max_speed:.3f} rad/s)"
    )
    return 0 if report.success else 1


def _reconstruct(args: argparse.Namespace) -> str:
    parts = [
        "dynmanip lift",
        f"--payload {args.payload:g}",
        f"--seed {args.seed}",
        f"--out {shlex.quote(str(args.out))}",
        f"--budget {args.budget}",
    ]
    if args.robot != "chiacchio3":
        parts.insert(1, f"--robot {args.robot}")
    if args.workers is not None:
        parts.append(f"--workers {args.workers}")
    if args.method != "cmaes":
        parts.append(f"--method {args.method}")
    for option in ACTUATOR_FIELDS:  # the --no-load-speed ... options
        value = getattr(args, option)
        if value is not None:
            parts.append(f"--{option.replace('_', '-')} {','.join(f'{v:g}' for v in value)}")
    return " ".join(parts)
