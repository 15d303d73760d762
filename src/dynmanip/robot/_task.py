"""The task space: which components of the end-effector frame's motion form the task vector.

The task is any subset of the six components of the end-effector frame's
motion in world-aligned axes (``LOCAL_WORLD_ALIGNED``): ``x, y, z``, the
linear acceleration of the frame origin in m/s^2, and ``rx, ry, rz``, the
angular acceleration of the frame in rad/s^2 (:data:`AXIS_NAMES`).  Its
Jacobian is the matching rows of the frame Jacobian, and ``jdot_qdot`` the
matching rows of the *classical* (not spatial) acceleration of the frame at
zero joint acceleration, so that Eq. (3) of the paper holds:
``x_dd = J q_dd + jdot_qdot``.  (The angular parts of the classical and the
spatial acceleration are the same vector; they differ only in the linear
part, by ``omega x v``.)  The task "position" ``x`` of an angular component is
the frame's orientation as a rotation vector (``log3`` of its rotation): it
locates the frame for plots and reports, but unlike the linear position its
time derivative is not the angular velocity, so analyses that move along
``x`` (the self-motion search) take linear tasks only.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import check_vector

__all__ = ["AXIS_NAMES", "LINEAR_AXES", "check_task_scale", "is_angular", "parse_axes"]

AXIS_NAMES = ("x", "y", "z", "rx", "ry", "rz")
"""Names of the task components, indexed as in :attr:`Robot.axes`: linear
acceleration of the frame origin along world x, y, z (m/s^2), then angular
acceleration of the frame about them (rad/s^2)."""

LINEAR_AXES = (0, 1, 2)
"""Indices of the linear components in :data:`AXIS_NAMES`."""


def parse_axes(axes: str | Sequence[int | str]) -> tuple[int, ...]:
    """Task components as indices into :data:`AXIS_NAMES`.

    ``"x,y,z,rx,ry,rz"`` (any comma-separated subset), the compact
    ``"xz"``/``"xyz"`` forms of linear components, one name (``"rz"``), or a
    sequence of names or indices 0..5: ``"x,rz"`` -> ``(0, 5)``.  The task
    vector keeps the order given.

    Raises
    ------
    ValueError
        For an unknown or repeated component, or an empty list.
    """
    hint = "use x, y, z, rx, ry, rz, comma-separated (e.g. 'x,y,z,rz'), or a compact 'xz'"
    if isinstance(axes, str):
        text = axes.strip().lower()
        if "," in text or text in AXIS_NAMES:
            names = [part.strip() for part in text.split(",")]
        else:
            names = list(text)
        unknown = [name for name in names if name not in AXIS_NAMES]
        if not text or unknown:
            what = f"unknown component {unknown[0]!r} in " if unknown and unknown[0] else ""
            raise ValueError(f"axes: {what}{axes!r}; {hint}")
        idx = tuple(AXIS_NAMES.index(name) for name in names)
    else:
        items = list(axes)
        idx = []
        for a in items:
            if isinstance(a, str) and a.strip().lower() in AXIS_NAMES:
                idx.append(AXIS_NAMES.index(a.strip().lower()))
            elif isinstance(a, (int, np.integer)) and not isinstance(a, bool) and 0 <= a < 6:
                idx.append(int(a))
            else:
                raise ValueError(f"axes must be names or indices 0..5 (x..rz), got {items!r}")
        idx = tuple(idx)
        if not idx:
            raise ValueError(f"axes must name at least one component; {hint}")
    if len(set(idx)) != len(idx):
        raise ValueError(f"axes must not repeat, got {axes!r}")
    return idx


def is_angular(name: str) -> bool:
    """Whether a task component name is angular (``rx``, ``ry``, ``rz``: rad/s^2)."""
    return name in AXIS_NAMES[3:]


def check_task_scale(task_scale: ArrayLike | None, m: int) -> NDArray[np.float64] | None:
    """Validated per-component weights for r*: None, or finite positive numbers of shape (m,)."""
    if task_scale is None:
        return None
    scale = check_vector("task_scale", task_scale, m)
    # bounded so that a weighted acceleration stays far inside the float range
    if not np.all((scale >= 1e-12) & (scale <= 1e12)):
        raise ValueError(
            f"task_scale must be positive numbers in [1e-12, 1e12], got {scale.tolist()}"
        )
    return scale
