"""The one number grammar of dynmanip's text inputs: command-line values, CSV cells, URDFs.

A number is an ASCII decimal literal (``1``, ``-0.5``, ``2.5e-3``); command-line
values and CSV cells may also be a multiple of pi (``pi/2``, ``-pi*3``).
Python's ``float()`` reads more (``1_0``, ``inf``, fullwidth digits, spaces
around the digits) and a URDF parser reads less, so every reader goes through
here.
"""

from __future__ import annotations

import math
import re

__all__ = ["DECIMAL", "is_decimal", "parse_count", "parse_number"]

DECIMAL = r"(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?"
"""An unsigned ASCII decimal literal, as a regular expression."""
_NUMBER = re.compile(rf"[+-]?{DECIMAL}")
_INTEGER = re.compile(r"[+-]?[0-9]+")
_PI = re.compile(rf"([+-]?)pi(?:([*/])({DECIMAL}))?", re.IGNORECASE)
_NON_FINITE = re.compile(r"[+-]?(?:inf|infinity|nan)", re.IGNORECASE)
_SHOWN = 40
"""Characters of a bad value quoted in an error message (a cell can be 128 KiB long)."""


def _shown(text: str) -> str:
    return repr(text if len(text) <= _SHOWN else text[:_SHOWN] + "...")


def parse_number(text: str, *, finite: bool = True) -> float:
    """Read one number of the grammar shared by the command line and the CSV files.

    The grammar, around optional blanks: an ASCII decimal literal with an
    optional sign and exponent (``-1.5``, ``.5``, ``2e-3``), or a multiple of
    pi: ``pi``, ``-pi``, ``pi/2``, ``-pi*0.25`` (one sign, in front; the factor
    an unsigned decimal literal; ``pi`` in any case).  Not numbers: ``1_0``
    (which ``float`` would read as 10), ``+-pi``, ``pi/inf``, ``pi/0``,
    non-ASCII digits, expressions of any other form.

    Parameters
    ----------
    text : str
    finite : bool, default True
        Reject ``inf``, ``nan`` and values that overflow (``1e400``,
        ``pi*1e308``) as "not a finite number".  With False the words
        ``inf``/``infinity``/``nan`` are read as such, for a caller whose own
        check names the option and its range.

    Returns
    -------
    float

    Raises
    ------
    ValueError
        ``'<text>' is not a number`` or ``'<text>' is not a finite number``
        (the text quoted, cut after 40 characters).

    Examples
    --------
    >>> parse_number("-pi/2") == -math.pi / 2, parse_number(" 2.5e1 ")
    (True, 25.0)
    """
    t = text.strip()
    if _NUMBER.fullmatch(t):
        value = float(t)
    elif (pi := _PI.fullmatch(t)) is not None:
        sign, op, factor = pi.groups()
        value = math.pi
        if op == "*":
            value *= float(factor)
        elif op == "/":
            if float(factor) == 0.0:
                raise ValueError(f"{_shown(t)} is not a number (division by zero)")
            value /= float(factor)
        value = -value if sign == "-" else value
    elif _NON_FINITE.fullmatch(t):
        if finite:
            raise ValueError(f"{_shown(t)} is not a finite number")
        return float(t)
    else:
        raise ValueError(f"{_shown(t)} is not a number")
    if finite and not math.isfinite(value):
        raise ValueError(f"{_shown(t)} is not a finite number")
    return value


def parse_count(text: str) -> int:
    """Read a whole number: ASCII digits with an optional sign, or an integral number
    of :func:`parse_number`'s grammar (``1e6``); ``1_000`` and ``2.5`` are refused.

    Raises
    ------
    ValueError
        ``'<text>' is not a whole number``.
    """
    t = text.strip()
    if _INTEGER.fullmatch(t):
        try:
            return int(t)
        except ValueError:  # more digits than Python converts (sys.get_int_max_str_digits)
            raise ValueError(f"{_shown(t)} has too many digits") from None
    if _NUMBER.fullmatch(t):
        value = float(t)
        if math.isfinite(value) and value == int(value):
            return int(value)
    raise ValueError(f"{_shown(t)} is not a whole number")


def is_decimal(text: str) -> bool:
    """Whether ``text`` is exactly one signed decimal literal (no spaces, no pi, no units)."""
    return _NUMBER.fullmatch(text) is not None
