"""Redundancy: self-motion with the end-effector held still, and posture search along it.

Case study B of the paper reconfigures a redundant arm while its end-effector
stays put, looking for the posture with the largest acceleration capability
in a given direction.  This module provides the pieces, for any arm with
``n > m``:

* :func:`self_motion_velocity` -- the joint velocity with ``J qd = 0`` and a
  chosen joint moving at a chosen speed (the paper: joint 1 at 1 rad/s, "the
  remaining joints move in accordance with the inverse kinematics solution
  given q1");
* :func:`planar3_self_motion` -- the self-motion of a planar three-link arm in
  closed form: both elbow branches as functions of ``q1`` and the ends of the
  ``q1`` interval where they join;
* :func:`trace_self_motion` -- the self-motion of any arm with one degree of
  redundancy by numerical continuation along the null space of ``J`` with a
  Newton correction back onto the end-effector position;
* :func:`posture_search` -- along a self-motion, the configuration with the
  largest acceleration along a direction, evaluated stationary (polytope
  corrected for gravity) and moving (corrected for velocity and gravity, with
  the self-motion velocity at that configuration).

Everything here works on plain arrays and a :class:`~dynmanip.robot.Robot`
(through its methods); nothing imports pinocchio.

Along a self-motion parametrized by the driving joint, the velocity
``qd = speed * n / n[drive]`` (``n`` the null vector of ``J``) diverges where
the curve turns back in that joint (``n[drive] = 0``).  For the planar
three-link arm driven by joint 1 these are the ends of the ``q1`` interval,
where links 2 and 3 are straight or folded and the two elbow branches meet;
the velocity bias, quadratic in ``qd``, diverges there too.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import check_direction, check_matrix, check_vector
from .capability import acceleration_polytope, directional_capability, signed_margin
from .dynamics import gravity_bias, velocity_bias
from .zonotope import Zonotope

__all__ = [
    "RANK_RTOL",
    "DRIVE_TOL",
    "self_motion_velocity",
    "Planar3SelfMotion",
    "planar3_self_motion",
    "planar3_ik",
    "SelfMotionCurve",
    "trace_self_motion",
    "project_to_position",
    "exit_saturation",
    "PostureOptimum",
    "PostureSearch",
    "posture_search",
    "refine_posture",
]

RANK_RTOL = 1e-9
"""A Jacobian whose smallest singular value is below ``RANK_RTOL`` times its largest
counts as singular."""

DRIVE_TOL = 1e-9
"""Below this norm of the null-space component along the drive joint (the null
space basis is orthonormal, so the norm is at most 1) the joint cannot drive the
self-motion."""


# ---------------------------------------------------------------------------
# Null-space velocity
# ---------------------------------------------------------------------------


def _check_index(name: str, value, n: int) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be an integer joint index, got {value!r}")
    if not 0 <= int(value) < n:
        raise ValueError(f"{name} must be a joint index in 0..{n - 1}, got {value}")
    return int(value)


def _check_speed(speed) -> float:
    try:
        s = float(speed)
    except (TypeError, ValueError):
        raise ValueError(f"speed must be a finite number, got {speed!r}") from None
    if not np.isfinite(s):
        raise ValueError(f"speed must be a finite number, got {speed!r}")
    return s


def _null_space(J: NDArray[np.float64], where: str = "") -> NDArray[np.float64]:
    """Orthonormal basis (n, n - m) of the null space of a full-row-rank J."""
    m, n = J.shape
    _, s, Vt = np.linalg.svd(J)
    if s.size == 0 or s[0] == 0.0 or s[-1] <= RANK_RTOL * s[0]:
        rank = int(np.sum(s > RANK_RTOL * (s[0] if s.size and s[0] > 0 else 1.0)))
        at = f" at {where}" if where else ""
        raise ValueError(
            f"J is singular{at} (rank {rank} < {m}): the configuration is a singularity, "
            "where the self-motion is not defined; start from a regular configuration"
        )
    return Vt[m:].T


def self_motion_velocity(J: ArrayLike, drive: int = 0, speed: float = 1.0) -> NDArray[np.float64]:
    """The joint velocity that keeps the end-effector still with one joint at a given speed.

    Solves ``J qd = 0`` with ``qd[drive] = speed``.  With one degree of
    redundancy (``n - m = 1``) the solution is unique,

    .. math:: \\dot q = s\\,\\frac{\\nu}{\\nu_k}, \\qquad J \\nu = 0,

    with ``k`` the drive joint and ``s`` the speed; with more redundancy it is
    the least-norm solution ``s N N_k^T / |N_k|^2`` (``N`` an orthonormal
    null-space basis, ``N_k`` its row ``k``).

    Parameters
    ----------
    J : (m, n) array_like
        Translational Jacobian with ``n > m`` and full row rank.
    drive : int, default 0
        Index (0-based) of the driving joint; the paper drives joint 1, index 0.
    speed : float, default 1.0
        Speed of the driving joint in rad/s (m/s for a prismatic joint).

    Returns
    -------
    qd : (n,) ndarray
        With ``J @ qd = 0`` and ``qd[drive] = speed``.

    Raises
    ------
    ValueError
        If the arm has no redundancy (``n <= m``), ``drive`` is not a joint
        index, ``speed`` is not finite, ``J`` is singular, or the drive joint
        cannot drive the self-motion because the null space of ``J`` has no
        component along it (the self-motion turns back in that joint here).

    Examples
    --------
    >>> J = [[-0.5, 0.5, 0.5], [0.8, 0.8, 0.0]]  # chiacchio3 at [pi/2, -pi/2, -pi/2]
    >>> self_motion_velocity(J, 0, 1.0).round(6).tolist()
    [1.0, -1.0, 2.0]
    """
    J = check_matrix("J", J)
    m, n = J.shape
    if n - m < 1:
        raise ValueError(
            f"J has shape {J.shape}: the arm has no redundancy (n - m = {n - m}), so the "
            "end-effector cannot be held still while the joints move"
        )
    drive = _check_index("drive", drive, n)
    speed = _check_speed(speed)
    N = _null_space(J)
    w = N[drive]
    norm = float(np.linalg.norm(w))
    if norm <= DRIVE_TOL:
        raise ValueError(
            f"joint {drive + 1} (index {drive}) cannot drive the self-motion here: the null "
            f"space of J has no component along it (|N_k| = {norm:.1e}); the self-motion "
            "turns back in this joint, choose another drive joint or configuration"
        )
    return speed * (N @ w) / norm**2


# ---------------------------------------------------------------------------
# Closed form for the planar three-link arm
# ---------------------------------------------------------------------------


def _wrap(angle, center=0.0):
    """Angles wrapped into [center - pi, center + pi)."""
    return (np.asarray(angle) - center + np.pi) % (2.0 * np.pi) - np.pi + center


def _planar_fk(lengths: NDArray[np.float64], q: NDArray[np.float64]) -> NDArray[np.float64]:
    phi = np.cumsum(q, axis=-1)
    return np.stack(
        [np.sum(lengths * np.cos(phi), axis=-1), np.sum(lengths * np.sin(phi), axis=-1)], axis=-1
    )


def _planar_jacobian(lengths: NDArray[np.float64], q: NDArray[np.float64]) -> NDArray[np.float64]:
    phi = np.cumsum(q)
    dx, dy = lengths * np.cos(phi), lengths * np.sin(phi)
    # Column i: z x (x_tip - p_i), the sums over the links from i outward.
    return np.vstack([-np.cumsum(dy[::-1])[::-1], np.cumsum(dx[::-1])[::-1]])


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
    q2 = _wrap(phi2 - q1, q2_center)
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
            q[i, 1:] = float(_wrap(phi2 - q1, float(self.q0[1]))), q3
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
        err = np.linalg.norm(_planar_fk(self.lengths, q) - self.x, axis=1)
        return SelfMotionCurve(
            q=q,
            x=self.x.copy(),
            position_error=err,
            arc_length=_arc_length(q, np.ones(3, dtype=bool), closed=True),
            closed=True,
            ends=("closed", "closed"),
            method="closed-form",
            elbow=elbow,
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
    x = _planar_fk(L, q0)
    rho = float(np.linalg.norm(x))
    a, b = abs(l2 - l3), l2 + l3
    q3w = float(_wrap(q0[2]))
    elbow = -1 if (q3w < 0 and abs(np.sin(q3w)) > 1e-12) else 1
    tiny = 1e-12 * max(1.0, float(L.max()))
    if rho <= tiny:
        # End-effector on the base axis: r = l1 for every q1.
        lo_d, hi_d, ends = -np.pi, np.pi, ("periodic", "periodic")
        theta_x, delta0 = float(q0[0]), 0.0
    else:
        theta_x = float(np.arctan2(x[1], x[0]))
        delta0 = float(_wrap(q0[0] - theta_x))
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
    if not _regular(_planar_jacobian(L, q0)) or hi_d - lo_d <= 1e-9:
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


# ---------------------------------------------------------------------------
# Numerical continuation for any arm with one degree of redundancy
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class SelfMotionCurve:
    """A sampled self-motion: configurations that keep the end-effector at ``x``.

    Attributes
    ----------
    q : (k, n) ndarray
        Configurations in order along the curve (continuous: revolute angles
        are not wrapped).
    x : (m,) ndarray
        The end-effector position held fixed.
    position_error : (k,) ndarray
        ``|x(q_i) - x|`` in m.
    arc_length : (k,) ndarray
        Joint-space arc length from the first point (rad), along the polyline.
    closed : bool
        True when the curve is a closed loop (its last point joins its first).
    ends : tuple of str
        Why the curve stops at its first and last point: ``"closed"``,
        ``"joint_limit"``, ``"singular"``, ``"corrector_failed"`` or
        ``"max_points"``.
    method : str
        ``"closed-form"`` or ``"continuation"``.
    elbow : (k,) int ndarray or None
        Branch (sign of ``q3``) of each point, for closed-form planar curves.
    """

    q: NDArray[np.float64]
    x: NDArray[np.float64]
    position_error: NDArray[np.float64]
    arc_length: NDArray[np.float64]
    closed: bool
    ends: tuple[str, str]
    method: str
    elbow: NDArray[np.int64] | None = None

    def __len__(self) -> int:
        return int(self.q.shape[0])


def _arc_length(q: NDArray[np.float64], periodic, closed: bool = False) -> NDArray[np.float64]:
    if len(q) < 2:
        return np.zeros(len(q))
    d = np.diff(q, axis=0)
    d[:, periodic] = _wrap(d[:, periodic])
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(d, axis=1))])


def _distance(a, b, periodic) -> float:
    d = np.asarray(a - b, dtype=float).copy()
    d[periodic] = _wrap(d[periodic])
    return float(np.linalg.norm(d))


def _newton(robot, q, x, tol: float, max_iter: int):
    """Gauss-Newton with the least-norm step back onto x(q) = x; (q, converged)."""
    for _ in range(max_iter):
        err = robot.position(q) - x
        if not np.all(np.isfinite(err)):
            return q, False
        if np.linalg.norm(err) <= tol:
            return q, True
        dq = np.linalg.lstsq(robot.jacobian(q), err, rcond=None)[0]
        q = q - dq
    return q, bool(np.linalg.norm(robot.position(q) - x) <= tol)


def project_to_position(
    robot, q: ArrayLike, x: ArrayLike, *, tol: float = 1e-10, max_iter: int = 30
) -> NDArray[np.float64]:
    """The configuration near ``q`` whose end-effector is at ``x`` (Newton, least-norm steps).

    Each step is ``q <- q - J^+ (x(q) - x)``, which moves orthogonally to the
    null space of ``J``: a point of the self-motion is projected onto the
    nearby curve.

    Parameters
    ----------
    robot : Robot
    q : (n,) array_like
        Initial configuration.
    x : (m,) array_like
        Target end-effector position in m.
    tol : float
        Required ``|x(q) - x|`` in m.
    max_iter : int

    Returns
    -------
    (n,) ndarray

    Raises
    ------
    ValueError
        If Newton's method does not reach ``tol``.
    """
    q = check_vector("q", q, robot.n)
    x = check_vector("x", x, robot.m)
    out, ok = _newton(robot, q, x, tol, max_iter)
    if not ok:
        raise ValueError(
            f"could not move the end-effector to {x.tolist()} from q = {q.tolist()} "
            f"within {tol:g} m"
        )
    return out


def _tangent(J: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.linalg.svd(J)[2][-1]


def _regular(J: NDArray[np.float64]) -> bool:
    s = np.linalg.svd(J, compute_uv=False)
    return bool(s[0] > 0 and s[-1] > RANK_RTOL * s[0])


def trace_self_motion(
    robot,
    q0: ArrayLike,
    *,
    step: float = 0.02,
    max_points: int = 5000,
    tol: float = 1e-10,
    drive: int = 0,
    periodic: ArrayLike | None = None,
) -> SelfMotionCurve:
    """Trace the self-motion through ``q0`` by continuation along the null space of J.

    Predictor-corrector continuation in joint-space arc length: from each
    point step ``step`` along the unit null vector of ``J`` (kept pointing the
    same way as the last step), then Newton-correct back onto the
    end-effector position with least-norm steps (:func:`project_to_position`);
    halve the step when the corrector fails or jumps.  The curve is traced
    first in the direction in which the drive joint increases, then, unless
    it closed into a loop, the other way from ``q0``.

    Parameters
    ----------
    robot : Robot
        An arm with exactly one degree of redundancy (``robot.n - robot.m == 1``).
    q0 : (n,) array_like
        Regular start configuration.
    step : float, default 0.02
        Predictor step in joint space (rad).
    max_points : int, default 5000
        Largest number of points of the curve.
    tol : float, default 1e-10
        End-effector position tolerance of the corrector, m.
    drive : int, default 0
        Joint whose increase sets the first tracing direction.
    periodic : (n,) array_like of bool, optional
        Joints whose angles are 2 pi-periodic (for detecting a closed loop on
        the torus); all joints by default.  Give ``False`` for prismatic ones.

    Returns
    -------
    SelfMotionCurve
        ``method="continuation"``; ``closed`` when the curve came back to
        ``q0``.  Tracing stops at joint limits (``robot.q_min/q_max``), at a
        singular ``J`` and after ``max_points`` points.

    Raises
    ------
    ValueError
        If the arm does not have exactly one degree of redundancy, ``q0`` is
        singular, or the arguments are out of range.
    """
    n, m = robot.n, robot.m
    if n - m != 1:
        what = "no redundancy" if n <= m else f"{n - m} degrees of redundancy"
        raise ValueError(
            f"numerical continuation needs exactly one degree of redundancy (n - m = 1); "
            f"{robot.name} has n = {n} joints and an m = {m} task: {what}"
        )
    q0 = check_vector("q0", q0, n)
    drive = _check_index("drive", drive, n)
    if not (np.isfinite(step) and step > 0):
        raise ValueError(f"step must be a positive number (rad), got {step!r}")
    if not (np.isfinite(tol) and tol > 0):
        raise ValueError(f"tol must be a positive number (m), got {tol!r}")
    if isinstance(max_points, bool) or int(max_points) != max_points or max_points < 2:
        raise ValueError(f"max_points must be an integer >= 2, got {max_points!r}")
    per = np.ones(n, dtype=bool) if periodic is None else np.asarray(periodic, dtype=bool)
    if per.shape != (n,):
        raise ValueError(f"periodic must have {n} entries, got shape {per.shape}")
    x0 = robot.position(q0)
    J0 = robot.jacobian(q0)
    _null_space(J0, where="q0")
    t0 = _tangent(J0)
    lead = drive if abs(t0[drive]) > DRIVE_TOL else int(np.argmax(np.abs(t0)))
    if t0[lead] < 0:
        t0 = -t0
    budget = int(max_points) - 1
    fwd, why_fwd = _march(robot, q0, x0, t0, step, budget, tol, per)
    if why_fwd == "closed":
        pts, ends, closed = [q0, *fwd], ("closed", "closed"), True
    else:
        bwd, why_bwd = _march(robot, q0, x0, -t0, step, budget - len(fwd), tol, per)
        if why_bwd == "closed":  # only possible in odd corner cases; keep one loop
            pts, ends, closed = [q0, *bwd], ("closed", "closed"), True
        else:
            pts, ends, closed = [*bwd[::-1], q0, *fwd], (why_bwd, why_fwd), False
    q = np.array(pts)
    err = np.linalg.norm(np.array([robot.position(p) for p in q]) - x0, axis=1)
    return SelfMotionCurve(
        q=q,
        x=x0,
        position_error=err,
        arc_length=_arc_length(q, per),
        closed=closed,
        ends=ends,
        method="continuation",
        elbow=None,
    )


def _march(robot, q0, x0, t, step, budget, tol, periodic):
    """Points from q0 (excluded) along tangent t; returns (points, why it stopped)."""
    pts: list[NDArray[np.float64]] = []
    q = q0
    h = step
    left_start = False
    q_lo, q_hi = robot.q_min, robot.q_max
    while len(pts) < budget:
        for _ in range(12):
            qc, ok = _newton(robot, q + h * t, x0, tol, 20)
            if ok and _distance(qc, q, periodic) < 2.0 * h:
                break
            h *= 0.5
        else:
            return pts, "corrector_failed"
        if np.any(qc < q_lo) or np.any(qc > q_hi):
            return pts, "joint_limit"
        J = robot.jacobian(qc)
        if not _regular(J):
            return pts, "singular"
        tn = _tangent(J)
        if tn @ t < 0:
            tn = -tn
        d0 = _distance(qc, q0, periodic)
        if left_start and d0 < 1.5 * step:
            return pts, "closed"
        if d0 > 3.0 * step:
            left_start = True
        pts.append(qc)
        q, t = qc, tn
        h = min(step, 2.0 * h)
    return pts, "max_points"


# ---------------------------------------------------------------------------
# Posture search
# ---------------------------------------------------------------------------


def exit_saturation(polytope: Zonotope, direction: ArrayLike) -> NDArray[np.int8]:
    """Which torque limits are active where the ray ``t d`` (t >= 0) leaves the polytope.

    At the exit point ``t* d`` (:func:`~dynmanip.capability.directional_capability`)
    the ray crosses a facet with outward normal ``nu``; the torques that reach
    that facet are ``tau_j`` at its upper limit where ``nu . g_j > 0``, at its
    lower limit where ``nu . g_j < 0``, and free where the generator ``g_j``
    lies in the facet.  When the exit point moves through a vertex of the
    polytope the pattern changes: the active torque constraint changes.

    Parameters
    ----------
    polytope : Zonotope
        E.g. an :class:`~dynmanip.capability.AccelerationPolytope`, whose
        generator ``j`` is joint ``j``'s column of ``J M^-1 L``.
    direction : (m,) array_like

    Returns
    -------
    (n_generators,) int8 ndarray
        +1 (at ``tau_max``), -1 (at ``tau_min``) or 0 (free) for each joint;
        all zeros when no facet is crossed (the ray misses a flat polytope or
        never leaves it).
    """
    d = check_direction("direction", direction, polytope.dim)
    G = polytope.generators
    out = np.zeros(G.shape[1], dtype=np.int8)
    if polytope.is_flat or G.shape[1] == 0:
        return out
    a = polytope.normals @ d
    along = a > 1e-12
    if not along.any():
        return out
    idx = np.flatnonzero(along)[np.argmin(polytope.offsets[along] / a[along])]
    proj = polytope.normals[idx] @ G
    scale = np.linalg.norm(G, axis=0)
    keep = np.abs(proj) > 1e-9 * np.maximum(scale, 1e-300)
    out[keep] = np.sign(proj[keep]).astype(np.int8)
    return out


@dataclass(frozen=True)
class _Eval:
    qd: NDArray[np.float64]
    static: float
    moving: float
    static_active: NDArray[np.int8]
    moving_active: NDArray[np.int8]
    static_margin: float
    moving_margin: float


def _translated(P, shift: NDArray[np.float64]):
    """The polytope P moved by ``shift`` (same generators and normals)."""
    return replace(
        P,
        center=P.center + shift,
        vertices=P.vertices + shift,
        offsets=P.offsets + P.normals @ shift,
    )


def _evaluate(robot, q, d, drive, speed, *, static=True, moving=True) -> _Eval:
    """Directional capability at q, at rest and moving with the self-motion velocity."""
    n = robot.n
    J = robot.jacobian(q)
    M = robot.mass_matrix(q)
    G = robot.gravity_torque(q)
    x_grav = gravity_bias(J, M, G)
    nan = float("nan")
    zeros = np.zeros(n, dtype=np.int8)
    st, st_act, st_mg = nan, zeros, nan
    mv, mv_act, mv_mg = nan, zeros, nan
    # The gravity-corrected polytope; the moving one is its translate by x_vel.
    P = acceleration_polytope(J, M, x_bias=x_grav, tau_min=robot.tau_min, tau_max=robot.tau_max)
    if static:
        t = directional_capability(P, d)
        if t is not None:
            st, st_act = t, exit_saturation(P, d)
        st_mg = signed_margin(P)
    try:
        qd = self_motion_velocity(J, drive, speed)
    except ValueError:  # singular here, or the drive joint turns back exactly here
        qd = np.full(n, nan)
    if moving and np.all(np.isfinite(qd)):
        x_vel = velocity_bias(J, M, robot.coriolis(q, qd), robot.jdot_qdot(q, qd))
        Pm = _translated(P, x_vel)
        t = directional_capability(Pm, d)
        if t is not None:
            mv, mv_act = t, exit_saturation(Pm, d)
        mv_mg = signed_margin(Pm)
    return _Eval(qd, st, mv, st_act, mv_act, st_mg, mv_mg)


@dataclass(frozen=True)
class PostureOptimum:
    """The best configuration along a self-motion for one condition.

    Attributes
    ----------
    condition : str
        ``"static"`` (robot at rest: polytope corrected for gravity) or
        ``"moving"`` (moving with the self-motion velocity: corrected for
        velocity and gravity).
    q : (n,) ndarray
        The configuration.
    qd : (n,) ndarray
        Self-motion velocity there (drive joint at the search's speed).
    accel : float
        Largest acceleration along the direction in this condition, m/s^2.
    accel_other : float
        The same quantity at ``q`` in the other condition (NaN when the ray
        misses the polytope there).
    active : (n,) int8 ndarray
        Torque saturation at the exit point (:func:`exit_saturation`).
    margin : float
        Signed margin of zero acceleration in this condition's polytope
        (:func:`~dynmanip.capability.signed_margin`): negative means the arm
        cannot keep the end-effector from accelerating in this state.
    index : int
        Index of the best sample of the search grid.
    grid_accel : float
        ``accel`` at that sample, before refinement.
    refined : bool
        Whether ``q`` came from refining between the neighbours of that
        sample (then ``accel >= grid_accel``).
    """

    condition: str
    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    accel: float
    accel_other: float
    active: NDArray[np.int8]
    margin: float
    index: int
    grid_accel: float
    refined: bool


@dataclass(frozen=True)
class PostureSearch:
    """Directional capability along a self-motion, stationary and moving.

    Attributes
    ----------
    q : (k, n) ndarray
        Configurations searched, in order along the self-motion.
    qd : (k, n) ndarray
        Self-motion velocity at each (``J qd = 0``, ``qd[drive] = speed``);
        NaN rows where it is undefined.
    x : (m,) ndarray
        End-effector position held fixed.
    direction : (m,) ndarray
        Unit direction of the objective.
    drive : int
        Driving joint (0-based).
    speed : float
        Its speed, rad/s.
    static_accel, moving_accel : (k,) ndarray
        Largest acceleration along ``direction`` (m/s^2) at rest (gravity
        only) and moving; NaN where the ray misses the polytope.
    static_active, moving_active : (k, n) int8 ndarray
        Torque saturation at the exit point (:func:`exit_saturation`); a
        change between neighbours means the exit point crossed a vertex.
    static_margin, moving_margin : (k,) ndarray
        Signed margin of zero acceleration in each polytope, m/s^2.
    static_best, moving_best : PostureOptimum or None
        The best configuration in each condition (None when the ray misses
        the polytope everywhere).
    """

    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    x: NDArray[np.float64]
    direction: NDArray[np.float64]
    drive: int
    speed: float
    static_accel: NDArray[np.float64]
    moving_accel: NDArray[np.float64]
    static_active: NDArray[np.int8]
    moving_active: NDArray[np.int8]
    static_margin: NDArray[np.float64]
    moving_margin: NDArray[np.float64]
    static_best: PostureOptimum | None
    moving_best: PostureOptimum | None

    @property
    def ratio(self) -> float:
        """``moving_best.accel / static_best.accel`` (NaN if either is missing)."""
        if self.static_best is None or self.moving_best is None:
            return float("nan")
        return self.moving_best.accel / self.static_best.accel

    def to_dict(self) -> dict:
        """The optima as JSON-ready values (the keys of ``dynmanip posture --json``)."""

        def opt(o: PostureOptimum | None, key: str) -> dict:
            if o is None:
                return {f"{key}_q": None, f"{key}_accel": None, f"{key}_qd": None}
            return {
                f"{key}_q": o.q.tolist(),
                f"{key}_accel": o.accel,
                f"{key}_qd": o.qd.tolist(),
                f"{key}_margin": o.margin,
                f"{key}_active": o.active.tolist(),
                f"{key}_grid_accel": o.grid_accel,
                f"{key}_refined": o.refined,
            }

        s, mv = self.static_best, self.moving_best
        return {
            "x": self.x.tolist(),
            "direction": self.direction.tolist(),
            "drive": self.drive,
            "speed": self.speed,
            "points": int(self.q.shape[0]),
            **opt(s, "static_best"),
            **opt(mv, "moving_best"),
            "moving_at_static_best": None if s is None else s.accel_other,
            "static_at_moving_best": None if mv is None else mv.accel_other,
            "ratio": self.ratio,
        }


def _finite_or_nan(v: float) -> float:
    return float(v) if np.isfinite(v) else float("nan")


def posture_search(
    robot,
    q: ArrayLike,
    direction: ArrayLike,
    *,
    drive: int = 0,
    speed: float = 1.0,
    x: ArrayLike | None = None,
    refine: bool = True,
    refine_levels: int = 6,
    refine_points: int = 12,
) -> PostureSearch:
    """Search a sampled self-motion for the best posture along a direction.

    At every configuration ``q_i`` the largest acceleration along ``d``
    (:func:`~dynmanip.capability.directional_capability`) is evaluated twice:
    *stationary*, with the polytope corrected for gravity only (``qd = 0``),
    and *moving*, with the polytope corrected for velocity and gravity at the
    self-motion velocity ``qd_i = self_motion_velocity(J(q_i), drive, speed)``.

    With ``refine`` the best sample of each condition is refined: points on
    the chords to its neighbours are projected back onto the end-effector
    position (:func:`project_to_position`), the best of them is kept and the
    bracket shrinks around it, ``refine_levels`` times.  This resolves kinks
    (local maxima where the exit point crosses a polytope vertex) and narrow
    peaks to about ``h (2 / refine_points)^refine_levels`` for grid step ``h``,
    but it cannot find a peak the grid did not sample at all.

    Parameters
    ----------
    robot : Robot
    q : (k, n) array_like
        Configurations along a self-motion, in order
        (:meth:`Planar3SelfMotion.configurations`, :attr:`SelfMotionCurve.q`).
    direction : (m,) array_like
        Direction of the objective, e.g. ``[-1, 0]`` (leftward); normalized.
    drive : int, default 0
        Driving joint (0-based) of the self-motion velocity.
    speed : float, default 1.0
        Its speed in rad/s.
    x : (m,) array_like, optional
        End-effector position of the self-motion; ``x(q[0])`` by default.
    refine : bool, default True
    refine_levels, refine_points : int
        Refinement depth and points per level.

    Returns
    -------
    PostureSearch

    Raises
    ------
    ValueError
        For a zero direction, a drive joint out of range, a non-finite speed
        or configurations of the wrong shape.
    """
    qs = check_matrix("q", q, (None, robot.n))
    if qs.shape[0] == 0:
        raise ValueError("q must contain at least one configuration")
    d = check_direction("direction", direction, robot.m)
    drive = _check_index("drive", drive, robot.n)
    speed = _check_speed(speed)
    x0 = robot.position(qs[0]) if x is None else check_vector("x", x, robot.m)
    evals = [_evaluate(robot, qi, d, drive, speed) for qi in qs]
    st = np.array([e.static for e in evals])
    mv = np.array([e.moving for e in evals])
    best: dict[str, PostureOptimum | None] = {}
    for cond, vals in (("static", st), ("moving", mv)):
        if not np.any(np.isfinite(vals)):
            best[cond] = None
            continue
        k = int(np.nanargmax(vals))
        best[cond] = _optimum(
            robot,
            qs,
            k,
            float(vals[k]),
            x0,
            d,
            drive,
            speed,
            cond,
            refine_levels if refine else 0,
            refine_points,
        )
    return PostureSearch(
        q=qs,
        qd=np.array([e.qd for e in evals]),
        x=x0,
        direction=d,
        drive=drive,
        speed=speed,
        static_accel=st,
        moving_accel=mv,
        static_active=np.array([e.static_active for e in evals]),
        moving_active=np.array([e.moving_active for e in evals]),
        static_margin=np.array([e.static_margin for e in evals]),
        moving_margin=np.array([e.moving_margin for e in evals]),
        static_best=best["static"],
        moving_best=best["moving"],
    )


def refine_posture(
    robot,
    q: ArrayLike,
    index: int,
    direction: ArrayLike,
    *,
    condition: str,
    drive: int = 0,
    speed: float = 1.0,
    x: ArrayLike | None = None,
    levels: int = 6,
    points: int = 12,
) -> PostureOptimum:
    """Refine the sample ``q[index]`` of a self-motion towards a local maximum.

    The step that :func:`posture_search` applies to its best samples, for any
    chosen sample: points on the chords from ``q[index]`` to its neighbours
    are projected back onto the end-effector position, the best one is kept
    and the bracket shrinks around it, ``levels`` times.

    Parameters
    ----------
    robot : Robot
    q : (k, n) array_like
        Configurations along a self-motion, in order.
    index : int
        The sample to start from.
    direction : (m,) array_like
    condition : {"static", "moving"}
        Which capability to maximize.
    drive, speed, x
        As for :func:`posture_search`.
    levels, points : int
        Refinement depth and points per level (``levels=0``: no refinement).

    Returns
    -------
    PostureOptimum
    """
    qs = check_matrix("q", q, (None, robot.n))
    index = _check_index("index", index, qs.shape[0])
    if condition not in ("static", "moving"):
        raise ValueError(f"condition must be 'static' or 'moving', got {condition!r}")
    d = check_direction("direction", direction, robot.m)
    drive = _check_index("drive", drive, robot.n)
    speed = _check_speed(speed)
    x0 = robot.position(qs[0]) if x is None else check_vector("x", x, robot.m)
    e = _evaluate(robot, qs[index], d, drive, speed)
    return _optimum(
        robot, qs, index, _value(e, condition), x0, d, drive, speed, condition, levels, points
    )


def _optimum(robot, qs, k, grid_value, x0, d, drive, speed, cond, levels, points):
    qb = qs[k]
    refined = False
    if levels > 0 and qs.shape[0] > 1:
        qr, vr = _refine(robot, qs, k, x0, d, drive, speed, cond, levels, points)
        if qr is not None and vr > grid_value:
            qb, refined = qr, True
    eb = _evaluate(robot, qb, d, drive, speed)  # both conditions at the chosen q
    other = "moving" if cond == "static" else "static"
    return PostureOptimum(
        condition=cond,
        q=np.array(qb, dtype=float),
        qd=eb.qd,
        accel=_finite_or_nan(_value(eb, cond)),
        accel_other=_finite_or_nan(_value(eb, other)),
        active=eb.static_active if cond == "static" else eb.moving_active,
        margin=eb.static_margin if cond == "static" else eb.moving_margin,
        index=int(k),
        grid_accel=_finite_or_nan(grid_value),
        refined=refined,
    )


def _value(e: _Eval, cond: str) -> float:
    v = e.static if cond == "static" else e.moving
    return v if np.isfinite(v) else -np.inf


def _refine(robot, qs, k, x0, d, drive, speed, cond, levels, points):
    """Shrinking-bracket search around sample k on the curve through its neighbours."""
    left = qs[max(k - 1, 0)]
    right = qs[min(k + 1, len(qs) - 1)]
    centre = qs[k]
    best_q, best_v = None, -np.inf
    for _ in range(int(levels)):
        # A polyline left -> centre -> right, sampled evenly in its parameter.
        ts = np.linspace(-1.0, 1.0, int(points) + 1)
        cands = [
            centre + t * (centre - left) if t < 0 else centre + t * (right - centre) for t in ts
        ]
        scored = []
        for c in cands:
            qc, ok = _newton(robot, c, x0, 1e-11, 30)
            if not ok:
                scored.append((-np.inf, qc, None))
                continue
            e = _evaluate(
                robot, qc, d, drive, speed, static=cond == "static", moving=cond == "moving"
            )
            scored.append((_value(e, cond), qc, e))
        j = int(np.argmax([s[0] for s in scored]))
        if scored[j][2] is None or not np.isfinite(scored[j][0]):
            break
        if scored[j][0] > best_v:
            best_q, best_v = scored[j][1], scored[j][0]
        centre = scored[j][1]
        left = scored[max(j - 1, 0)][1]
        right = scored[min(j + 1, len(scored) - 1)][1]
    return best_q, best_v
