"""The explorer's ``--trajectory``: a States CSV, or a wider table that contains one.

:meth:`dynmanip.states.States.read_csv` reads the ``trajectory`` command's
format (``t, q1..qn[, qd1..qdn]``) and refuses unknown columns, so that a
misspelt column does not pass unnoticed.  Case C's ``trajectory.csv`` carries
those columns and twenty more (torques, energies, ...); the explorer only
plays a motion, so it takes such a file's ``t, q, qd`` columns and leaves the
rest.  Every other check (finite numbers, increasing time, the right number
of joints) is the States one.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from ..states import States, StatesFileError

__all__ = ["read_trajectory"]


def read_trajectory(path: str | Path, n: int) -> States:
    """The states of a trajectory CSV for an ``n``-joint robot.

    Parameters
    ----------
    path : path-like
        A CSV with a header row holding ``t``, ``q1..qn`` and optionally
        ``qd1..qdn``; other columns are ignored.
    n : int

    Raises
    ------
    StatesFileError
        Naming the file and, for a bad cell, its line and column.
    """
    try:
        return States.read_csv(path, n)
    except StatesFileError as exc:
        if "unexpected" not in str(exc) or "missing" in str(exc):
            raise
    path = Path(path)
    with path.open(newline="", encoding="utf-8-sig") as fh:
        rows = csv.reader(fh)
        header = [h.strip() for h in next(rows)]
        names = ["t"] + [f"q{i}" for i in range(1, n + 1)]
        qd_names = [f"qd{i}" for i in range(1, n + 1)]
        has_qd = all(c in header for c in qd_names)
        names += qd_names if has_qd else []
        index = [header.index(c) for c in names]
        data = []
        for line, row in enumerate(rows, start=2):
            if not any(cell.strip() for cell in row):
                continue
            values = []
            for c, i in zip(names, index):
                cell = row[i].strip() if i < len(row) else ""
                try:
                    v = float(cell)
                except ValueError:
                    v = math.nan
                if not math.isfinite(v):
                    raise StatesFileError(
                        f"{path.name}: line {line}, column {c}: {cell[:40]!r} is not a finite "
                        "number"
                    )
                values.append(v)
            data.append(values)
    if not data:
        raise StatesFileError(f"{path.name}: no data rows after the header")
    arr = np.array(data)
    try:
        return States.from_arrays(arr[:, 1 : n + 1], arr[:, n + 1 :] if has_qd else None, arr[:, 0])
    except ValueError as exc:
        raise StatesFileError(f"{path.name}: {exc}") from None
