"""The ``dynmanip`` command line.

Each subcommand lives in its own module of this package and provides
``register(subparsers)``, which adds its parser and sets ``func`` to a
function ``run(args) -> int``.  User errors (``ValueError`` and its
subclasses) and output that cannot be written become one line on stderr and
exit status 2; see :func:`main`.
"""

from __future__ import annotations

import argparse
import difflib
import errno
import importlib
import os
import re
import sys
import warnings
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


# One or two commands per subcommand, shown at the end of its --help.
_EXAMPLES = {
    "analyze": [
        "dynmanip analyze --q pi/2,-pi/2,-pi/2 --qd 1,1,1 --direction -1,0",
        "dynmanip analyze --robot panda --q 0,-0.785,0,-2.356,0,1.571,0.785 --json",
    ],
    "explore": ["dynmanip explore --robot chiacchio3", "dynmanip explore --robot panda --port 0"],
    "lift": ["dynmanip lift --payload 6.5 --seed 3 --budget 4000 --out lift-seed3"],
    "posture": ["dynmanip posture --q 1.5708,-1.5708,-1.5708 --direction -1,0 --speed 1"],
    "reproduce": ["dynmanip reproduce", "dynmanip reproduce case-a --out reproduction"],
    "robots": ["dynmanip robots"],
    "sweep": [
        "dynmanip sweep --robot panda --samples 20000 --seed 1 --speed 1 --out sweep-panda",
        "dynmanip sweep --grid 30 --speed 2 --out sweep-planar     # 30^3 states",
    ],
    "trajectory": [
        "dynmanip trajectory --robot panda --input examples/panda_reach.csv --out traj-panda",
    ],
    "velocity": ["dynmanip velocity --q pi/2,-pi/2,-pi/2 --speed 3 --fraction 0.5"],
}


class _Parser(argparse.ArgumentParser):
    #: the command line being parsed, so that an error can point at a mistyped option
    argv: list[str] = []

    def error(self, message: str):  # one line, exit status 2
        prog, mistyped = _mistyped_option(self, self.argv)
        if mistyped and (
            message.startswith("unrecognized arguments")
            or message.startswith("the following arguments are required")
        ):
            message = mistyped  # the cause, not its consequence (--qq reported as "no --q")
        else:
            prog = self.prog
        sys.stderr.write(f"{prog}: error: {message}\n")
        raise SystemExit(2)


def _options(parser: argparse.ArgumentParser, argv: list[str]) -> tuple[str, set[str]]:
    """The prog and long options of the (sub)command ``argv`` runs."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for token in argv:
                if token in action.choices:
                    return _options(action.choices[token], argv)
    longs = {s for a in parser._actions for s in a.option_strings if s.startswith("--")}
    return parser.prog, longs


def _mistyped_option(parser: argparse.ArgumentParser, argv: list[str]) -> tuple[str, str | None]:
    """The command's prog and, for the first unknown option, what to say about it.

    ``unrecognized option --directon; did you mean --direction?``
    """
    prog, known = _options(parser, argv)
    for token in argv:
        name = token.split("=", 1)[0]
        if not name.startswith("--") or name in known:
            continue
        if sum(k.startswith(name) for k in known) == 1:  # argparse takes unique prefixes
            continue
        close = difflib.get_close_matches(name, sorted(known), n=1, cutoff=0.6)
        hint = f"; did you mean {close[0]}?" if close else f"; see '{prog} --help'"
        return prog, f"unrecognized option {name}{hint}"
    return prog, None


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
    for name, command in sub.choices.items():
        if name in _EXAMPLES and not command.epilog:
            command.epilog = "examples:\n" + "\n".join(f"  {e}" for e in _EXAMPLES[name])
            command.formatter_class = argparse.RawDescriptionHelpFormatter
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
    """Entry point of the ``dynmanip`` console script.

    Returns the exit status: 0 on success, 2 after one line on stderr for bad
    input or output that cannot be written (a full disk, a closed stdout).
    Warnings raised while a command runs (numpy's RuntimeWarning, a
    dependency's UserWarning) and what libraries log are shown after it
    succeeds and dropped when it fails, so that a failure stays one line.  A
    reader that stops reading (``dynmanip ... | head``) is not an error: the
    rest of the output is dropped silently and the status is the command's.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    # The command line writes figures to files and never shows them.
    os.environ.setdefault("MPLBACKEND", "Agg")
    from ._common import held_log_records

    with warnings.catch_warnings(record=True) as caught:
        with held_log_records() as held:
            code, command = _run(argv)
            if code == 2:  # the one error line is written: nothing else
                held.clear()
        code = _finish_output(code, command)
    if code != 2:
        for w in caught:
            warnings.showwarning(w.message, w.category, w.filename, w.lineno, w.file, w.line)
    return code


def _run(argv: list[str]) -> tuple[int, str]:
    """Parse and run one command; returns its exit status and the command's name."""
    parser = build_parser()
    _Parser.argv = _join_negative_values(argv)
    try:
        args = parser.parse_args(_Parser.argv)
    except SystemExit as exc:  # --help, --version, or a usage error already printed
        return (int(exc.code or 0) if not isinstance(exc.code, str) else 2), ""
    command = args.command
    try:
        return int(args.func(args) or 0), command
    # ValueError: bad input; ArithmeticError: e.g. a simulation diverging for an absurd payload.
    except (ValueError, ArithmeticError) as exc:
        message = in_option_terms(" ".join(str(exc).split()), getattr(args, "options", {}))
        return _error(command, message), command
    except BrokenPipeError:  # e.g. piped into `head`: the reader has what it wanted
        _discard_stdout()
        return 0, command
    except OSError as exc:
        if exc.filename is None and _flush_stdout() is not None:  # it was stdout that failed
            return _error(command, f"cannot write to standard output: {exc.strerror or exc}"), ""
        # an output folder that cannot be written, a file that vanished
        where = f": {exc.filename}" if exc.filename else ""
        return _error(command, f"{exc.strerror or exc}{where}"), command
    except RecursionError:
        return _error(command, "the input nests too deeply to be read"), command
    except MemoryError:
        return _error(command, "out of memory; ask for fewer states or points"), command


def _error(command: str, message: str) -> int:
    """Write ``dynmanip COMMAND: error: MESSAGE`` as one line on stderr; returns 2."""
    prog = f"dynmanip {command}" if command else "dynmanip"
    try:
        sys.stderr.write(f"{prog}: error: {message}\n")
        sys.stderr.flush()
    except OSError:  # stderr itself is gone: the status still says it
        pass
    return 2


def _finish_output(code: int, command: str) -> int:
    """Flush stdout while errors can still be reported; a failure is one line and status 2.

    Without this, the interpreter flushes at exit, prints "Exception ignored ...
    OSError" and exits with status 120 (``dynmanip robots > /dev/full``).
    """
    failure = _flush_stdout()
    if failure is None or isinstance(failure, BrokenPipeError):
        return code
    if code == 2:  # the one error line is already written
        return code
    return _error(command, f"cannot write to standard output: {failure.strerror or failure}")


def _flush_stdout() -> OSError | None:
    """Flush stdout; on failure point it at the null device and return the error."""
    if sys.stdout is None:  # started with file descriptor 1 closed: print() wrote nothing
        return OSError(errno.EBADF, "it is closed")
    try:
        sys.stdout.flush()
    except OSError as exc:
        _discard_stdout()
        return exc
    return None


def _discard_stdout() -> None:
    """Send what stdout still holds to the null device (the Python docs' note on SIGPIPE),
    so that the interpreter's last flush at exit succeeds silently."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # a replaced stdout (tests) has no file
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, fd)
    finally:
        os.close(devnull)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
