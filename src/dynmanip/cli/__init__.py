"""The ``dynmanip`` command line.

Each subcommand lives in its own module of this package and provides
``register(subparsers)``, which adds its parser and sets ``func`` to a
function ``run(args) -> int``.  User errors (``ValueError`` and its
subclasses) become one line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import importlib
import os
import re
import sys
from collections.abc import Sequence

__all__ = ["main", "build_parser", "in_option_terms"]

# Subcommand modules, in the order they are listed in --help.
_SUBCOMMANDS = (
    "analyze",
    "explore",
    "lift",
    "posture",
    "reproduce",
    "robots",
    "sweep",
    "trajectory",
    "velocity",
)

_NEGATIVE_VALUE = re.compile(r"^-(\d|\.\d|pi)", re.IGNORECASE)
_LEADING_NAME = re.compile(r"^((?:state \d+: )?)([a-z_][a-z0-9_]*)(?= must| is |: )")


def in_option_terms(message: str, options: dict[str, str]) -> str:
    """A library message about an argument, in the words of the command line.

    The library names its arguments (``q must have 3 entries ...``); the
    command line calls them by their options (``--q must have 3 entries ...``).
    ``options`` maps argument names to option strings.
    """
    match = _LEADING_NAME.match(message)
    if match and match.group(2) in options:
        return match.group(1) + options[match.group(2)] + message[match.end(2) :]
    return message


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit status 2
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(2)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every registered subcommand."""
    from .. import __version__

    parser = _Parser(
        prog="dynmanip",
        description="Velocity-dependent dynamic manipulability of serial arms.",
    )
    parser.add_argument("--version", action="version", version=f"dynmanip {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name in _SUBCOMMANDS:
        importlib.import_module(f"{__name__}.{name}").register(sub)
    return parser


def _join_negative_values(argv: Sequence[str]) -> list[str]:
    """Let ``--q -1.57,0.5,0`` mean ``--q=-1.57,0.5,0``.

    argparse would read a token starting with '-' as an option; a value
    that starts like a negative number is glued to the option before it.
    """
    out: list[str] = []
    for token in argv:
        prev = out[-1] if out else ""
        if _NEGATIVE_VALUE.match(token) and prev.startswith("--") and "=" not in prev:
            out[-1] = f"{prev}={token}"
        else:
            out.append(token)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``dynmanip`` console script."""
    argv = list(sys.argv[1:] if argv is None else argv)
    # The command line writes figures to files and never shows them.
    os.environ.setdefault("MPLBACKEND", "Agg")
    parser = build_parser()
    try:
        args = parser.parse_args(_join_negative_values(argv))
    except SystemExit as exc:  # --help, --version, or a usage error already printed
        return int(exc.code or 0) if not isinstance(exc.code, str) else 2
    try:
        return int(args.func(args) or 0)
    # ValueError: bad input; ArithmeticError: e.g. a simulation diverging for an absurd payload.
    except (ValueError, ArithmeticError) as exc:
        message = in_option_terms(" ".join(str(exc).split()), getattr(args, "options", {}))
        sys.stderr.write(f"dynmanip {args.command}: error: {message}\n")
        return 2
    except BrokenPipeError:  # e.g. piped into `head`
        return 0
    except OSError as exc:  # an output folder that cannot be written, a file that vanished
        where = f": {exc.filename}" if exc.filename else ""
        sys.stderr.write(f"dynmanip {args.command}: error: {exc.strerror or exc}{where}\n")
        return 2


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
