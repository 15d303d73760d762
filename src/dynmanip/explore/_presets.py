"""States the explorer offers with one click: the paper's figures, and a home posture.

For the paper's arm: the state of Figure 1 and the four postures of Figure 3
(case study B: the best static and the best moving posture along the
self-motion that holds the end-effector at (0.8, 0.5), each at rest and
moving along that self-motion with joint 1 at 1 rad/s).  The Figure 3 values
are those :func:`dynmanip.studies.case_b.compute` finds (the test suite
checks that they still are).  For the Panda: its "ready" posture.  For every
arm: a home posture (zero, or the middle of the joint range where zero lies
outside it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..studies.paper import CASE_A_Q, CASE_A_QD_DIRECTION, CASE_B_DIRECTION

__all__ = ["Preset", "presets_for", "FIGURE3_STATIC_BEST", "FIGURE3_MOVING_BEST"]


@dataclass(frozen=True)
class Preset:
    """A named state of the arm.

    Attributes
    ----------
    name : str
        Shown in the preset menu.
    q, qd : tuple of float
        Joint positions (rad) and velocities (rad/s).
    direction : tuple of float or None
        Task direction for the directional capability, or None to keep the
        current one.
    """

    name: str
    q: tuple[float, ...]
    qd: tuple[float, ...]
    direction: tuple[float, ...] | None = None


FIGURE3_STATIC_BEST = (
    (1.6894796654368895, -1.6984738764552703, -1.3226545499340674),
    (1.0, -1.1549627897412946, 2.2013636411051043),
)
"""Case B's best static posture (67.3 m/s^2 leftward at rest) and its self-motion velocity."""

FIGURE3_MOVING_BEST = (
    (2.0212004194313984, -2.297327480738088, -0.09678851494628612),
    (1.0, -9.793047827607477, 24.26289013696659),
)
"""Case B's best moving posture (202.9 m/s^2 leftward when moving) and its self-motion velocity."""

PANDA_READY = (0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4)
"""The Panda's customary "ready" posture."""


def _home(robot) -> tuple[float, ...]:
    lo, hi = np.asarray(robot.q_min, float), np.asarray(robot.q_max, float)
    inside = (lo <= 0.0) & (hi >= 0.0)
    mid = np.where(np.isfinite(lo) & np.isfinite(hi), 0.5 * (lo + hi), 0.0)
    return tuple(float(v) for v in np.where(inside, 0.0, mid))


def presets_for(robot) -> list[Preset]:
    """The presets offered for ``robot`` (the first one is the explorer's starting state).

    Parameters
    ----------
    robot : RobotModel

    Returns
    -------
    list of Preset
    """
    n = robot.n
    rest = (0.0,) * n
    name = getattr(robot, "name", "")
    if name == "chiacchio3" and n == 3:
        left = tuple(CASE_B_DIRECTION)
        (sq, sqd), (mq, mqd) = FIGURE3_STATIC_BEST, FIGURE3_MOVING_BEST
        return [
            Preset(
                "Figure 1: q = [π/2, −π/2, −π/2], q̇ = [1, 1, 1]",
                tuple(float(v) for v in CASE_A_Q),
                tuple(float(v) for v in CASE_A_QD_DIRECTION),
            ),
            Preset("Figure 3a: best static posture, at rest", sq, rest, left),
            Preset("Figure 3b: best static posture, moving", sq, sqd, left),
            Preset("Figure 3c: best moving posture, at rest", mq, rest, left),
            Preset("Figure 3d: best moving posture, moving", mq, mqd, left),
            Preset("Hanging down, at rest (case C's start)", (-np.pi / 2, 0.0, 0.0), rest),
        ]
    out = []
    if name == "panda" and n == 7:
        out.append(Preset("ready posture, at rest", PANDA_READY, rest))
        out.append(Preset("ready posture, joint 1 at 1 rad/s", PANDA_READY, (1.0,) + rest[1:]))
    out.append(Preset("home posture, at rest", _home(robot), rest))
    return out
