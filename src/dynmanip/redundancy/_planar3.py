"""The self-motion of a planar three-link arm in closed form: both elbow branches as
functions of joint 1, and the ends of the joint-1 interval where they join."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import check_vector
from ..robot import planar_fk, planar_jacobian, wrap_angle
from ._continuation import SelfMotionCurve, arc_length, is_regular

__all__ = ["BRANCHES", "Planar3SelfMotion", "planar3_ik", "planar3_self_motion"]

BRANCHES = ("both", "start", "other")
"""Closed form: the whole loop, the start's elbow branch, or the other one."""

_SIGN = {1: "q3 > 0", -1: "q3 < 0"}


def _check_lengths(lengths: ArrayLike) -> NDArray[np.float64]:
    L = check_vector("lengths", lengths, 3)
    if np.any(L <= 0):
        raise ValueError(f"lengths must be positive, got {L.tolist()}")
    return L


def planar3_ik(
    lengths: ArrayLike,
    x: ArrayLike,
    q1: ArrayLike,
    *,
    elbow: int,
    q2_center: float = 0.0,
    atol: float = 1e-9,
) -> NDArray[np.float64]:
    """Closed-form inverse kinematics of a planar three-link arm given joint 1.

    With joint 1 at ``q1`` the elbow sits at ``p1 = l1 (cos q1, sin q1)`` and
    links 2 and 3 form a two-link chain that must reach ``x`` from there:

    .. math:: \\cos q_3 = \\frac{r^2 - l_2^2 - l_3^2}{2 l_2 l_3}, \\qquad
              r = |x - p_1|,

    ``q3 = elbow * arccos(...)`` and ``q2 = atan2(x - p1) - atan2(l3 sin q3,
    l2 + l3 cos q3) - q1``.

    Parameters
    ----------
    lengths : (3,) array_like
        Link lengths in m.
    x : (2,) array_like
        End-effector position in m.
    q1 : float or (k,) array_like
        Joint-1 angles in rad.
    elbow : {+1, -1}
        Branch: the sign of ``q3``.
    q2_center : float, default 0
        ``q2`` is wrapped into ``[q2_center - pi, q2_center + pi)``.
    atol : float
        How far ``|cos q3|`` may exceed 1 (round-off at the ends of the reach
        interval) before a ``q1`` counts as out of reach.

    Returns
    -------
    q : (k, 3) ndarray
        ``[q1, q2, q3]`` with ``q3`` in ``[-pi, pi]``.

    Raises
    ------
    ValueError
        If a ``q1`` is out of reach (links 2 and 3 cannot reach ``x`` from
        the elbow) or ``elbow`` is not +1 or -1.

    Examples
    --------
    >>> planar3_ik([1.0, 0.8, 0.5], [0.8, 0.5], 1.5707963, elbow=-1).round(4).tolist()
    [[1.5708, -1.5708, -1.5708]]
    """
    L = _check_lengths(lengths)
    x = check_vector("x", x, 2)
    q1 = np.atleast_1d(np.asarray(q1, dtype=float))
    if q1.ndim != 1 or not np.all(np.isfinite(q1)):
        raise ValueError(f"q1 must be a finite number or vector, got {q1.tolist()}")
    if elbow not in (1, -1):
        raise ValueError(f"elbow must be +1 or -1 (the sign of q3), got {elbow!r}")
    l1, l2, l3 = L
    v = x[None, :] - l1 * np.column_stack([np.cos(q1), np.sin(q1)])
    r2 = np.sum(v**2, axis=1)
    c3 = (r2 - l2**2 - l3**2) / (2.0 * l2 * l3)
    bad = np.abs(c3) > 1.0 + atol
    if np.any(bad):
        raise ValueError(
            f"q1 = {q1[bad][0]!r} is out of reach: links 2 and 3 cannot reach x = "
            f"{x.tolist()} from the elbow (|x - p1| = {np.sqrt(r2[bad][0]):.6g} m, reach "
            f"[{abs(l2 - l3):.6g}, {l2 + l3:.6g}] m)"
        )
    q3 = elbow * np.arccos(np.clip(c3, -1.0, 1.0))
    phi2 = np.arctan2(v[:, 1], v[:, 0]) - np.arctan2(l3 * np.sin(q3), l2 + l3 * np.cos(q3))
    q2 = wrap_angle(phi2 - q1, q2_center)
    return np.column_stack([q1, q2, q3])


@dataclass(frozen=True)
class Planar3SelfMotion:
    """The self-motion of a planar three-link arm through a start configuration, in closed form.

    Holding the end-effector at ``x``, joint 1 can move over an interval
    ``[q1_min, q1_max]`` on which links 2 and 3 reach ``x`` from the elbow.
    Over it there are two branches, ``q3 > 0`` and ``q3 < 0``
    (:func:`planar3_ik`); at an end of the interval where the reach condition
    ``|l2 - l3| <= r <= l2 + l3`` is tight, ``q3`` is 0 (links 2 and 3
    straight) or ``+-pi`` (folded), the two branches meet there, and the
    self-motion is one closed loop: up one branch, back along the other.
    The joint-1 velocity of the self-motion vanishes at those ends, so driving
    joint 1 at a fixed speed needs unbounded speeds of joints 2 and 3 there.

    Attributes
    ----------
    lengths : (3,) ndarray
        Link lengths in m.
    x : (2,) ndarray
        End-effector position held fixed, in m.
    q0 : (3,) ndarray
        Start configuration.
    q1_min, q1_max : float
        The interval of ``q1`` (in rad, containing ``q0[0]``) over which the
        self-motion exists.
    ends : tuple of str
        What happens at ``q1_min`` and at ``q1_max``: ``"straight"`` (links 2
        and 3 aligned, ``q3 = 0``, ``|x - p1| = l2 + l3``), ``"folded"``
        (``q3 = +-pi``, ``|x - p1| = |l2 - l3|``) -- the branches join -- or
        ``"periodic"`` (the reach condition is never tight: ``q1`` turns full
        circle, the interval is ``q0[0] -+ pi`` and the branches never meet).
    elbow : int
        Branch of the start, the sign of ``q3`` (+1 when ``q0`` is itself at
        a junction).
    """

    lengths: NDArray[np.float64]
    x: NDArray[np.float64]
    q0: NDArray[np.float64]
    q1_min: float
    q1_max: float
    ends: tuple[str, str]
    elbow: int

    @property
    def joined(self) -> bool:
        """True when the two branches meet at the ends (one closed loop)."""
        return self.ends[0] != "periodic"

    def configurations(self, q1: ArrayLike, elbow: int | None = None) -> NDArray[np.float64]:
        """Configurations on a branch at the given joint-1 angles, shape (k, 3).

        ``elbow`` defaults to the start's branch; ``q2`` is kept within pi of
        the start's ``q2``.
        """
        e = self.elbow if elbow is None else elbow
        return planar3_ik(self.lengths, self.x, q1, elbow=e, q2_center=float(self.q0[1]))

    def grid(self, num: int) -> NDArray[np.float64]:
        """``num`` equally spaced joint-1 angles strictly inside the interval, shape (num,).

        ``q1_i = q1_min + (i + 1) h`` with ``h = (q1_max - q1_min) / (num + 1)``:
        the ends, where the self-motion velocity diverges, are excluded.
        Grids with ``num + 1`` a multiple of each other nest.
        """
        if isinstance(num, bool) or int(num) != num or num < 1:
            raise ValueError(f"num must be a positive integer, got {num!r}")
        num = int(num)
        return self.q1_min + (self.q1_max - self.q1_min) * np.arange(1, num + 1) / (num + 1)

    def end_configurations(self) -> NDArray[np.float64]:
        """The configurations at ``q1_min`` and ``q1_max``, shape (2, 3).

        Where the branches join these are the junctions, common to both
        branches, with ``q3`` exactly 0 (straight) or ``+-pi`` (folded) rather
        than the ``arccos`` of a rounded cosine.
        """
        q = self.configurations([self.q1_min, self.q1_max])
        l1, l2, l3 = self.lengths
        for i, kind in enumerate(self.ends):
            if kind == "periodic":
                continue
            q1 = q[i, 0]
            v = self.x - l1 * np.array([np.cos(q1), np.sin(q1)])
            q3 = 0.0 if kind == "straight" else self.elbow * np.pi
            phi2 = np.arctan2(v[1], v[0]) - np.arctan2(l3 * np.sin(q3), l2 + l3 * np.cos(q3))
            q[i, 1:] = float(wrap_angle(phi2 - q1, float(self.q0[1]))), q3
        return q

    def loop(self, num: int = 400) -> SelfMotionCurve:
        """The whole self-motion as one curve, sampled densely near the ends.

        For joined branches: the start's branch from ``q1_min`` to ``q1_max``
        followed by the other branch back, each with ``num`` points spaced as
        ``cos`` of equal angles (dense where the branches meet), the junctions
        included once -- a closed loop.  For ``"periodic"`` ends only the
        start's branch (itself closed, with ``q1`` turning full circle).
        """
        if isinstance(num, bool) or int(num) != num or num < 3:
            raise ValueError(f"num must be an integer >= 3, got {num!r}")
        theta = np.linspace(np.pi, 0.0, int(num))
        mid, half = 0.5 * (self.q1_min + self.q1_max), 0.5 * (self.q1_max - self.q1_min)
        q1 = mid + half * np.cos(theta)
        if not self.joined:
            q = self.configurations(q1[:-1])
            elbow = np.full(len(q), self.elbow)
        else:
            up = self.configurations(q1)
            down = self.configurations(q1[::-1][1:-1], -self.elbow)
            q = np.vstack([up, down])
            elbow = np.concatenate([np.full(len(up), self.elbow), np.full(len(down), -self.elbow)])
        return self._curve(q, elbow, closed=True)

    def sampled(self, points: int, branch: str = "both") -> SelfMotionCurve:
        """The self-motion at ``points`` joint-1 angles per branch, ends excluded (:meth:`grid`).

        Parameters
        ----------
        points : int
            Joint-1 samples per branch, strictly inside the interval: the
            posture search needs the finite self-motion velocity.
        branch : {"both", "start", "other"}
            The whole loop (up the start's elbow branch, back along the
            other), the start's branch only (the paper's Figure 4) or the
            other branch.
        """
        if branch not in BRANCHES:
            raise ValueError(f"branch must be one of {', '.join(BRANCHES)}, got {branch!r}")
        q1 = self.grid(points)
        other = -self.elbow
        if branch == "start":
            q, elbow = self.configurations(q1), np.full(q1.size, self.elbow)
        elif branch == "other":
            q, elbow = self.configurations(q1, other), np.full(q1.size, other)
        else:
            q = np.vstack([self.configurations(q1), self.configurations(q1[::-1], other)])
            elbow = np.concatenate([np.full(q1.size, self.elbow), np.full(q1.size, other)])
        label = {
            "start": f"{_SIGN[self.elbow]} (the start's)",
            "other": _SIGN[other],
            "both": "both (the whole loop)",
        }[branch]
        return self._curve(q, elbow, closed=branch == "both" and self.joined, branch=label)

    def _curve(self, q, elbow, *, closed: bool, branch: str | None = None) -> SelfMotionCurve:
        return SelfMotionCurve(
            q=q,
            x=self.x.copy(),
            position_error=np.linalg.norm(planar_fk(self.lengths, q) - self.x, axis=1),
            arc_length=arc_length(q, np.ones(3, dtype=bool), closed=closed),
            closed=closed,
            ends=("closed", "closed") if closed else ("interval_end", "interval_end"),
            method="closed-form",
            elbow=elbow,
            branch=branch,
            q1_range=(self.q1_min, self.q1_max),
            q1_ends=tuple(self.ends),
        )


def planar3_self_motion(lengths: ArrayLike, q0: ArrayLike) -> Planar3SelfMotion:
    """The closed-form self-motion of a planar three-link arm through ``q0``.

    Parameters
    ----------
    lengths : (3,) array_like
        Link lengths in m (relative joint angles, as in
        :func:`~dynmanip.robot.planar_chain`).
    q0 : (3,) array_like
        Start configuration in rad; the end-effector is held at its position.

    Returns
    -------
    Planar3SelfMotion

    Raises
    ------
    ValueError
        If the start is a singular configuration (then ``q1`` cannot move at
        all, e.g. the arm stretched out).

    Examples
    --------
    >>> sm = planar3_self_motion([1.0, 0.8, 0.5], [1.5707963, -1.5707963, -1.5707963])
    >>> round(sm.q1_min, 4), round(sm.q1_max, 4), sm.ends, sm.elbow
    (0.8631, 2.0232, ('folded', 'straight'), -1)
    """
    L = _check_lengths(lengths)
    q0 = check_vector("q0", q0, 3)
    l1, l2, l3 = L
    x = planar_fk(L, q0)
    rho = float(np.linalg.norm(x))
    a, b = abs(l2 - l3), l2 + l3
    q3w = float(wrap_angle(q0[2]))
    elbow = -1 if (q3w < 0 and abs(np.sin(q3w)) > 1e-12) else 1
    tiny = 1e-12 * max(1.0, float(L.max()))
    if rho <= tiny:
        # End-effector on the base axis: r = l1 for every q1.
        lo_d, hi_d, ends = -np.pi, np.pi, ("periodic", "periodic")
        theta_x, delta0 = float(q0[0]), 0.0
    else:
        theta_x = float(np.arctan2(x[1], x[0]))
        delta0 = float(wrap_angle(q0[0] - theta_x))
        # r^2(D) = l1^2 + rho^2 - 2 l1 rho cos D grows with |D|; r >= a <=> cos D <= ca.
        ca = (l1**2 + rho**2 - a**2) / (2.0 * l1 * rho)
        cb = (l1**2 + rho**2 - b**2) / (2.0 * l1 * rho)
        d_a = float(np.arccos(ca)) if ca < 1.0 else 0.0
        d_b = float(np.arccos(cb)) if cb > -1.0 else np.pi
        if d_a == 0.0 and d_b == np.pi:
            lo_d, hi_d, ends = delta0 - np.pi, delta0 + np.pi, ("periodic", "periodic")
        elif d_a == 0.0:
            lo_d, hi_d, ends = -d_b, d_b, ("straight", "straight")
        elif d_b == np.pi:
            if delta0 >= 0:
                lo_d, hi_d = d_a, 2.0 * np.pi - d_a
            else:
                lo_d, hi_d = d_a - 2.0 * np.pi, -d_a
            ends = ("folded", "folded")
        elif delta0 >= 0:
            lo_d, hi_d, ends = d_a, d_b, ("folded", "straight")
        else:
            lo_d, hi_d, ends = -d_b, -d_a, ("straight", "folded")
    if not is_regular(planar_jacobian(L, q0)) or hi_d - lo_d <= 1e-9:
        raise ValueError(
            f"q0 = {q0.tolist()} is a singular configuration (J loses rank there); the "
            "self-motion is not defined at a singularity, start from a regular configuration"
        )
    shift = float(q0[0]) - theta_x - delta0  # a multiple of 2 pi
    return Planar3SelfMotion(
        lengths=L,
        x=x,
        q0=q0,
        q1_min=theta_x + lo_d + shift,
        q1_max=theta_x + hi_d + shift,
        ends=ends,
        elbow=elbow,
    )
