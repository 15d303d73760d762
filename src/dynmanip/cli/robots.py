"""``dynmanip robots``: list the robots known by name."""

from __future__ import annotations

import argparse


def register(sub) -> None:
    parser = sub.add_parser("robots", help="list the robots known by name")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..robot import describe_robots

    for name, text in describe_robots().items():
        print(f"{name:14s} {text}")
    return 0
