"""A sequence of robot states, its one CSV format, and the analysis along it.

:class:`States` is the one type for "states of a robot in order": a
trajectory read from a file, a simulated lift (:class:`~dynmanip.simulation.Trajectory`
is a States with torques and energies), a velocity ray.  :func:`analyze_along`
analyses any of them with the batched kernel.

The CSV format (read by :meth:`States.read_csv`, written by
:meth:`States.write_csv`, used by ``dynmanip trajectory``): a header row with
``t, q1..qn`` and optionally ``qd1..qdn``, in any order, one state per row,
every cell a finite number (decimal, or a multiple of pi such as ``pi/2``).
Without ``qd`` columns the velocities are ``np.gradient(q, t)``.
"""

from __future__ import annotations

import csv
import itertools
import math
from array import array
from collections import Counter
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._grammar import parse_number
from ._validation import MAX_LINE_CHARS, MAX_STEPS, check_matrix, check_vector

__all__ = ["States", "StatesFileError", "analyze_along"]

_MAX_LISTED = 5
"""Column names listed in an error message before "and N more": headers can be long."""


class StatesFileError(ValueError):
    """A states CSV file that cannot be read: the message names the file, line and column."""


@dataclass(frozen=True, kw_only=True)
class States:
    """Robot states in order.

    Attributes
    ----------
    t : (T,) ndarray
        Times in s, strictly increasing (or the sample index when there are none).
    q, qd : (T, n) ndarray
        Joint positions and velocities.
    qd_source : str
        ``"given"``, or ``"differentiated"`` when ``qd`` is ``np.gradient(q, t)``.
    """

    t: NDArray[np.float64]
    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    qd_source: str = "given"

    def __len__(self) -> int:
        return int(self.q.shape[0])

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.q.shape[1])

    def subset(self, index) -> States:
        """The states at ``index`` (a slice, mask or index array), as a plain :class:`States`."""
        return States(t=self.t[index], q=self.q[index], qd=self.qd[index], qd_source=self.qd_source)

    def at_most(self, count: int) -> States:
        """Every k-th state, with k the smallest stride that leaves at most ``count`` states."""
        return self.subset(slice(None, None, max(1, math.ceil(len(self) / count))))

    @classmethod
    def from_arrays(
        cls, q: ArrayLike, qd: ArrayLike | None = None, t: ArrayLike | None = None
    ) -> States:
        """States from arrays; without ``qd`` the velocities are differentiated over ``t``.

        Parameters
        ----------
        q : (T, n) array_like
        qd : (T, n) array_like, optional
            By default ``np.gradient(q, t, axis=0)`` (needs T >= 2).
        t : (T,) array_like, optional
            Strictly increasing times; the sample index by default.
        """
        q = check_matrix("q", q)
        T = q.shape[0]
        t = np.arange(T, dtype=float) if t is None else check_vector("t", t, T)
        if T > 1 and np.any(np.diff(t) <= 0):
            raise ValueError("t must increase strictly")
        if qd is not None:
            return cls(t=t, q=q, qd=check_matrix("qd", qd, q.shape))
        if T < 2:
            raise ValueError("at least two states are needed to differentiate q (no qd given)")
        return cls(t=t, q=q, qd=np.gradient(q, t, axis=0), qd_source="differentiated")

    @classmethod
    def read_csv(cls, path: str | Path, n: int, *, other_columns: str = "refuse") -> States:
        """Read ``t, q1..qn[, qd1..qdn]`` from a CSV file with a header row.

        ``other_columns="refuse"`` (the default) makes any other column an
        error, so that a misspelt one does not pass unnoticed; ``"ignore"``
        reads the states out of a wider table (case C's ``trajectory.csv``,
        which also holds torques and energies).

        Columns may come in any order; every cell must be a finite number of
        the package's one number grammar (:func:`~dynmanip._grammar.parse_number`:
        decimal literals and multiples of pi, not ``1_0``); a leading
        byte-order mark is ignored.  Without qd columns the velocities are
        ``np.gradient(q, t, axis=0)`` (second-order central differences
        inside, first-order at the ends).  At most
        :data:`~dynmanip._validation.MAX_STEPS` data rows and lines of at most
        :data:`~dynmanip._validation.MAX_LINE_CHARS` characters are read; the
        file is parsed row by row into one float array.

        Raises
        ------
        StatesFileError
            Naming the file and, for a bad cell, its line, data row and column.
        """
        path = Path(path)
        name = path.name
        try:
            with path.open(newline="", encoding="utf-8-sig") as fh:  # a BOM is not part of "t"
                rows = _rows(csv.reader(_lines(fh, name)), name)
                header = next(rows, None)
                if header is None or not any(cell.strip() for cell in header):
                    raise StatesFileError(
                        f"{name}: empty file; expected a header row {_expected(n)}"
                    )
                header = [cell.strip() for cell in header]
                if other_columns not in ("refuse", "ignore"):
                    raise ValueError(
                        f"other_columns must be 'refuse' or 'ignore', got {other_columns!r}"
                    )
                wanted, columns = _columns(header, n, name, other_columns == "ignore")
                arr = _data(rows, header, wanted, columns, name)
        except OSError as exc:
            raise StatesFileError(f"cannot read {path}: {exc.strerror or exc}") from None
        except UnicodeDecodeError:
            raise StatesFileError(f"{name}: not a text CSV file") from None
        t, q = arr[:, 0], arr[:, 1 : n + 1]
        bad = np.flatnonzero(np.diff(t) <= 0)
        if bad.size:
            k = int(bad[0]) + 1  # 0-based data row that fails
            raise StatesFileError(
                f"{name}: column t must increase strictly; data row {k + 1} has t = {t[k]:g} "
                f"after t = {t[k - 1]:g}"
            )
        if len(wanted) > n + 1:
            return cls(t=t, q=q, qd=arr[:, n + 1 :])
        if t.size < 2:
            raise StatesFileError(
                f"{name}: at least two rows are needed to differentiate q (no qd columns)"
            )
        return cls(t=t, q=q, qd=np.gradient(q, t, axis=0), qd_source="differentiated")

    def columns(self) -> dict[str, NDArray[np.float64]]:
        """The CSV columns ``t, q1..qn, qd1..qdn``."""
        cols = {"t": self.t}
        cols.update({f"q{j + 1}": self.q[:, j] for j in range(self.n)})
        cols.update({f"qd{j + 1}": self.qd[:, j] for j in range(self.n)})
        return cols

    def write_csv(self, path: str | Path, extra: Mapping[str, ArrayLike] | None = None) -> Path:
        """Write the states as :meth:`read_csv` reads them, and ``extra`` columns after them.

        :meth:`read_csv` rejects columns it does not know (a misspelt ``qd``
        column must not pass unnoticed): a file with ``extra`` columns is for
        other readers.
        """
        from .report import write_csv

        return write_csv(Path(path), {**self.columns(), **(extra or {})})


def _expected(n: int) -> str:
    return f"t, q1..q{n}[, qd1..qd{n}]"


def _lines(fh, name: str):
    """The file's lines, refusing one longer than MAX_LINE_CHARS before csv splits it."""
    for number in itertools.count(1):
        line = fh.readline(MAX_LINE_CHARS + 1)
        if not line:
            return
        if len(line) > MAX_LINE_CHARS and not line.endswith("\n"):
            raise StatesFileError(
                f"{name}: line {number} is longer than {MAX_LINE_CHARS:,} characters "
                "(a row of states is a few hundred; is this a CSV file?)"
            )
        yield line


def _rows(reader, name: str):
    """CSV rows; a cell over the csv module's size limit is reported, not raised as csv.Error."""
    while True:
        try:
            row = next(reader)
        except StopIteration:
            return
        except csv.Error as exc:
            line = reader.line_num
            where = f"line {line} ({'the header' if line == 1 else f'data row {line - 1}'})"
            if "field limit" in str(exc):
                raise StatesFileError(
                    f"{name}: {where}: a cell is longer than {csv.field_size_limit():,} characters"
                ) from None
            raise StatesFileError(f"{name}: {where}: {exc}") from None
        yield row


def _columns(
    header: list[str], n: int, name: str, ignore_others: bool = False
) -> tuple[list[str], list[int]]:
    """The columns to read (t, q, and qd when present) and their positions; linear in the
    number of columns."""
    counts = Counter(header)
    dupes = sorted(h for h, c in counts.items() if c > 1)
    if dupes:
        raise StatesFileError(f"{name}: repeated columns {_listed(dupes)}")
    q_cols = [f"q{i}" for i in range(1, n + 1)]
    qd_cols = [f"qd{i}" for i in range(1, n + 1)]
    has_qd = any(c in counts for c in qd_cols)
    wanted = ["t", *q_cols, *(qd_cols if has_qd else [])]
    known = set(wanted)
    missing = [c for c in wanted if c not in counts]
    extra = [] if ignore_others else [c for c in header if c not in known]
    if missing or extra:
        parts = [f"missing {_listed(missing)}"] if missing else []
        parts += [f"unexpected {_listed(extra)}"] if extra else []
        raise StatesFileError(
            f"{name}: expected columns {_expected(n)} for a {n}-joint robot; {'; '.join(parts)}"
        )
    index = {h: i for i, h in enumerate(header)}
    return wanted, [index[c] for c in wanted]


def _data(rows, header: list[str], wanted: list[str], columns: list[int], name: str):
    """The wanted columns of every data row, as one (rows, columns) float array."""
    data = array("d")
    count = 0
    width = len(header)
    for line_no, row in enumerate(rows, start=2):
        if not any(cell.strip() for cell in row):
            continue  # blank line
        if len(row) != width:
            raise StatesFileError(
                f"{name}: line {line_no} (data row {line_no - 1}) has {len(row):,} cells, "
                f"the header has {width:,}"
            )
        count += 1
        if count > MAX_STEPS:
            raise StatesFileError(
                f"{name}: more than {MAX_STEPS:,} data rows (the most states analysed in one "
                "run); split the file or keep every k-th row"
            )
        data.extend(_number(row[i], name, line_no, wanted[j]) for j, i in enumerate(columns))
    if not count:
        raise StatesFileError(f"{name}: no data rows after the header")
    return np.frombuffer(data, dtype=np.float64).reshape(count, len(wanted)).copy()


def _number(cell: str, name: str, line_no: int, column: str) -> float:
    try:
        return parse_number(cell)
    except ValueError as exc:
        where = f"{name}: line {line_no} (data row {line_no - 1}), column {column}"
        raise StatesFileError(f"{where}: {exc}") from None


def _listed(names: list[str]) -> str:
    """The first few names, then how many more: a header can have 100 000 columns."""
    shown = ", ".join(_short(c) for c in names[:_MAX_LISTED])
    rest = len(names) - _MAX_LISTED
    return shown + (f" and {rest:,} more" if rest > 0 else "")


def _short(column: str) -> str:
    if not column:
        return "''"
    return column if len(column) <= 40 else column[:40] + "..."


def analyze_along(
    robot,
    states: States,
    *,
    direction: ArrayLike | None = None,
    facets: bool = False,
    chunk_size: int | None = None,
    progress: Callable[[int], object] | None = None,
):
    """The capability analysis at every state of a sequence (batched).

    Parameters
    ----------
    robot : RobotModel
    states : States
        Or anything with ``q`` and ``qd`` arrays of shape (T, n).
    direction : (m,) array_like, optional
        Task direction for the directional capability.
    facets : bool, default False
        Keep the packed facets.
    chunk_size : int, optional
        States per chunk (default :data:`~dynmanip.analysis.DEFAULT_CHUNK_SIZE`).
    progress : callable, optional
        Called with the number of states finished after each chunk.

    Returns
    -------
    BatchAnalysis
        One row per state.
    """
    from .analysis import DEFAULT_CHUNK_SIZE, analyze_batch

    return analyze_batch(
        robot,
        states.q,
        states.qd,
        direction=direction,
        facets=facets,
        chunk_size=DEFAULT_CHUNK_SIZE if chunk_size is None else chunk_size,
        progress=progress,
    )
