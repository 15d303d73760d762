"""The explorer's ``--trajectory``: a States CSV, or a wider table that contains one.

:meth:`dynmanip.states.States.read_csv` reads the ``trajectory`` command's
format (``t, q1..qn[, qd1..qdn]``).  Case C's ``trajectory.csv`` carries those
columns and twenty more (torques, energies, ...); the explorer only plays a
motion, so it reads such a file with ``other_columns="ignore"``.  Every check
(the number grammar, increasing time, the right number of joints) is the
States one.
"""

from __future__ import annotations

from pathlib import Path

from ..states import States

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
    return States.read_csv(path, n, other_columns="ignore")
