"""The ``dynmanip`` command line.

Each subcommand lives in its own module of this package and provides
``register(subparsers)``, which adds its parser and sets ``func`` to a
function ``run(args) -> int``.  User errors (``ValueError`` and its
subclasses) become one line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import importlib
import re
import sys
from collections.abc import Sequence

__all__ = ["main", "build_parser"]

# Subcommand modules, in the order they are listed in --help.
_SUBCOMMANDS = (
    "analyze",
    "lift",
    "posture",
    "reproduce",
    "robots",
    "sweep",
    "trajectory",
    "velocity",
)

_NEGATIVE_VALUE = re.compile(r"^-(\d|\.\d|pi)", re.IGNORECASE)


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
    parser = build_parser()
    try:
        args = parser.parse_args(_join_negative_values(argv))
    except SystemExit as exc:  # --help, --version, or a usage error already printed
        return int(exc.code or 0) if not isinstance(exc.code, str) else 2
    try:
        return int(args.func(args) or 0)
    # ValueError: bad input; ArithmeticError: e.g. a simulation diverging for an absurd payload.
    except (ValueError, ArithmeticError) as exc:
        message = " ".join(str(exc).split())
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
