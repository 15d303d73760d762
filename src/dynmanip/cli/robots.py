"""``dynmanip robots``: list the robots known by name."""

from __future__ import annotations

import argparse


def register(sub) -> None:
    parser = sub.add_parser(
        "robots",
        help="list the robots known by name",
        description=(
            "List the robots --robot NAME accepts: the paper's planar arms, and with the "
            "[robots] extra the Panda, UR5, UR10 and xArm7 from example-robot-data, with "
            "their joints and end-effector frames.  Any other arm: --urdf FILE --frame NAME."
        ),
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..robot import describe_robots

    for name, text in describe_robots().items():
        print(f"{name:14s} {text}")
    return 0
