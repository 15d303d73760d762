"""The self-motion of any arm with one degree of redundancy, by numerical continuation
along the null space of J with a Newton correction back onto the end-effector position."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._linalg import RANK_RTOL
from .._validation import MAX_POINTS, check_count, check_vector
from ..robot import wrap_angle
from ._null_space import DRIVE_TOL, check_index, null_space

__all__ = [
    "SelfMotionCurve",
    "arc_length",
    "is_regular",
    "newton",
    "project_to_position",
    "trace_self_motion",
]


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
    branch : str or None
        Closed form: which elbow branch(es) the samples follow, in words.
    q1_range : (float, float) or None
        Closed form: the interval of joint 1 over which the self-motion exists.
    q1_ends : (str, str) or None
        Closed form: what happens at its ends (``"straight"``, ``"folded"``, ``"periodic"``).
    step : float or None
        Continuation: the predictor step, rad.
    """

    q: NDArray[np.float64]
    x: NDArray[np.float64]
    position_error: NDArray[np.float64]
    arc_length: NDArray[np.float64]
    closed: bool
    ends: tuple[str, str]
    method: str
    elbow: NDArray[np.int64] | None = None
    branch: str | None = None
    q1_range: tuple[float, float] | None = None
    q1_ends: tuple[str, str] | None = None
    step: float | None = None

    def __len__(self) -> int:
        return int(self.q.shape[0])

    def within(self, joint: int, low: float, high: float) -> tuple[NDArray[np.float64], bool]:
        """The samples with ``low <= q[joint] <= high``, and whether they form one piece.

        One piece: consecutive along the curve (no step between two kept
        samples longer than three typical steps), so that refining between
        neighbours does not interpolate across a gap.

        Raises
        ------
        ValueError
            If no sample lies in the range.
        """
        keep = (self.q[:, joint] >= low) & (self.q[:, joint] <= high)
        if not keep.any():
            raise ValueError(
                f"no configuration of the self-motion has joint {joint + 1} within "
                f"[{low:g}, {high:g}]"
            )
        kept = self.q[keep]
        if kept.shape[0] == self.q.shape[0]:
            return kept, True
        steps = np.linalg.norm(np.diff(kept, axis=0), axis=1)
        typical = np.median(np.linalg.norm(np.diff(self.q, axis=0), axis=1))
        return kept, bool(np.all(steps <= 3.0 * typical))

    def describe(self) -> dict:
        """How the curve was made, as JSON-ready values (the keys of ``dynmanip posture``)."""
        if self.method == "closed-form":
            return {
                "method": self.method,
                "branch": self.branch,
                "q1_range": list(self.q1_range),
                "q1_ends": list(self.q1_ends),
            }
        return {
            "method": self.method,
            "closed": self.closed,
            "ends": list(self.ends),
            "step": self.step,
            "max_position_error": float(self.position_error.max()),
        }


def arc_length(q: NDArray[np.float64], periodic, closed: bool = False) -> NDArray[np.float64]:
    if len(q) < 2:
        return np.zeros(len(q))
    d = np.diff(q, axis=0)
    d[:, periodic] = wrap_angle(d[:, periodic])
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(d, axis=1))])


def _distance(a, b, periodic) -> float:
    d = np.asarray(a - b, dtype=float).copy()
    d[periodic] = wrap_angle(d[periodic])
    return float(np.linalg.norm(d))


def newton(robot, q, x, tol: float, max_iter: int):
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
    out, ok = newton(robot, q, x, tol, max_iter)
    if not ok:
        raise ValueError(
            f"could not move the end-effector to {x.tolist()} from q = {q.tolist()} "
            f"within {tol:g} m"
        )
    return out


def _tangent(J: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.linalg.svd(J)[2][-1]


def is_regular(J: NDArray[np.float64]) -> bool:
    """Whether J has full row rank (its smallest singular value is not zero to RANK_RTOL)."""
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
        Joint (0-based) whose increase sets the first tracing direction.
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
    drive = check_index("drive", drive, n)
    if not (np.isfinite(step) and step > 0):
        raise ValueError(f"step must be a positive number (rad), got {step!r}")
    if not (np.isfinite(tol) and tol > 0):
        raise ValueError(f"tol must be a positive number (m), got {tol!r}")
    max_points = check_count(
        "max_points", max_points, minimum=2, maximum=MAX_POINTS, why="each point is kept"
    )
    per = np.ones(n, dtype=bool) if periodic is None else np.asarray(periodic, dtype=bool)
    if per.shape != (n,):
        raise ValueError(f"periodic must have {n} entries, got shape {per.shape}")
    x0 = robot.position(q0)
    J0 = robot.jacobian(q0)
    null_space(J0, where="q0")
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
        arc_length=arc_length(q, per),
        closed=closed,
        ends=ends,
        method="continuation",
        step=float(step),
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
            qc, ok = newton(robot, q + h * t, x0, tol, 20)
            if ok and _distance(qc, q, periodic) < 2.0 * h:
                break
            h *= 0.5
        else:
            return pts, "corrector_failed"
        if np.any(qc < q_lo) or np.any(qc > q_hi):
            return pts, "joint_limit"
        J = robot.jacobian(qc)
        if not is_regular(J):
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
