"""Capability measures on the acceleration polytope.

* :func:`acceleration_polytope` -- the zonotope of Eq. (12);
* :func:`signed_margin` and :func:`acceleration_radius` -- the largest ball
  around the end-effector's zero acceleration that fits in the polytope at
  this state (the paper's r*, footnote 1);
* :func:`directional_capability` -- the largest acceleration along a
  direction (case study B);
* :func:`empirical_beta` -- the constant of Eq. (19) along a velocity sweep.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ._validation import check_direction, check_torque_limits, check_vector
from .dynamics import torque_to_acceleration
from .zonotope import Zonotope, _zonotope

__all__ = [
    "AccelerationPolytope",
    "acceleration_polytope",
    "signed_margin",
    "acceleration_radius",
    "distance_to_polytope",
    "directional_capability",
    "empirical_beta",
]


@dataclass(frozen=True)
class AccelerationPolytope(Zonotope):
    """The set of end-effector accelerations reachable with admissible torques, Eq. (12).

    A :class:`~dynmanip.zonotope.Zonotope` whose generators are the columns
    of ``J M^-1 L`` (L the half-range of the torque limits) and whose centre
    is ``x_bias + J M^-1 (tau_min + tau_max) / 2`` -- just ``x_bias`` for
    symmetric limits.  Units: m/s^2.
    """


def acceleration_polytope(
    J: ArrayLike,
    M: ArrayLike,
    tau_limits: ArrayLike | None = None,
    *,
    tau_min: ArrayLike | None = None,
    tau_max: ArrayLike | None = None,
    x_bias: ArrayLike | None = None,
) -> AccelerationPolytope:
    """The acceleration polytope ``{J M^-1 tau + x_bias : tau_min <= tau <= tau_max}``.

    .. math:: \\ddot{x} = J M^{-1} L \\tilde\\tau + \\ddot{x}_{bias},
              \\quad \\|\\tilde\\tau\\|_\\infty \\le 1 \\qquad (12)

    Parameters
    ----------
    J : (m, n) array_like
        Translational Jacobian, m in {1, 2, 3}.
    M : (n, n) array_like
        Mass matrix.
    tau_limits : (n,) array_like, optional
        Symmetric torque limits (the diagonal of L).
    tau_min, tau_max : (n,) array_like, optional
        Asymmetric torque limits, keyword-only pair.
    x_bias : (m,) array_like, optional
        Acceleration bias x_vel + x_grav; zero by default.

    Returns
    -------
    AccelerationPolytope

    Examples
    --------
    >>> P = acceleration_polytope([[1.0, 0.0], [0.0, 1.0]], [[1.0, 0.0], [0.0, 1.0]], [2.0, 1.0])
    >>> P.offsets.tolist()
    [1.0, 2.0, 1.0, 2.0]
    """
    JMinv = torque_to_acceleration(J, M)
    m, n = JMinv.shape
    lo, hi = check_torque_limits(n, tau_limits, tau_min=tau_min, tau_max=tau_max)
    bias = np.zeros(m) if x_bias is None else check_vector("x_bias", x_bias, m)
    return _polytope_from_map(JMinv, lo, hi, bias)


def _polytope_from_map(JMinv, lo, hi, bias, svd=None) -> AccelerationPolytope:
    """:func:`acceleration_polytope` from a validated ``J M^-1``, limits and bias.

    ``svd`` may pass ``np.linalg.svd(JMinv * (hi - lo) / 2)`` when the caller
    has it already (the ellipsoid uses the same matrix).
    """
    gens, center = JMinv * (0.5 * (hi - lo)), bias + JMinv @ (0.5 * (lo + hi))
    return _zonotope(gens, center, svd=svd, cls=AccelerationPolytope)


def distance_to_polytope(polytope: Zonotope, point: ArrayLike | None = None) -> float:
    """Euclidean distance from ``point`` (default: the origin) to the polytope.

    Solved exactly as the box-constrained least-squares problem
    ``min |c + G s - p|`` over ``|s|_inf <= 1`` (bounded-variable least
    squares); 0 when the point lies in the polytope.

    Parameters
    ----------
    polytope : Zonotope
    point : (m,) array_like, optional
        Defaults to the origin (zero acceleration).

    Returns
    -------
    float
    """
    p = np.zeros(polytope.dim) if point is None else check_vector("point", point, polytope.dim)
    if polytope.contains(p):
        return 0.0
    from scipy.optimize import lsq_linear  # imported here: scipy.optimize is slow to import

    G = polytope.generators
    if G.shape[1] == 0:
        return float(np.linalg.norm(polytope.center - p))
    res = lsq_linear(G, p - polytope.center, bounds=(-1.0, 1.0), method="bvls", tol=1e-12)
    return float(np.linalg.norm(G @ res.x + polytope.center - p))


def signed_margin(polytope: Zonotope, point: ArrayLike | None = None) -> float:
    """Signed distance from ``point`` (default: zero acceleration) to the polytope boundary.

    Positive inside (the radius of the largest ball centred at the point that
    fits in the polytope, ``min_i (d_i - n_i . p)``), negative outside (minus
    the Euclidean distance to the polytope), and 0 on the boundary.  A flat
    polytope has no interior, so its margin is never positive.

    Parameters
    ----------
    polytope : Zonotope
    point : (m,) array_like, optional
        Defaults to the origin, x_dd = 0: the end-effector not accelerating.

    Returns
    -------
    float
    """
    p = np.zeros(polytope.dim) if point is None else check_vector("point", point, polytope.dim)
    slack = float(np.min(polytope.offsets - polytope.normals @ p))
    if slack > polytope.tolerance and not polytope.is_flat:
        return slack
    return 0.0 - distance_to_polytope(polytope, p)  # 0.0 - 0.0 is +0.0, never -0.0


def acceleration_radius(polytope: Zonotope, point: ArrayLike | None = None) -> float:
    """The acceleration radius r*: the largest ball around ``point`` inside the polytope.

    The paper's per-state r* (footnote 1 of Section III-A): the radius of the
    largest sphere centred on the end-effector's zero acceleration that fits
    in the polytope at this state; 0 when zero acceleration lies outside (or
    the polytope is flat).  Equal to ``max(0, signed_margin(...))``.

    Parameters
    ----------
    polytope : Zonotope
    point : (m,) array_like, optional
        Centre of the ball; defaults to the origin (zero acceleration).

    Returns
    -------
    float
        In m/s^2.

    Examples
    --------
    >>> from dynmanip.zonotope import zonotope
    >>> acceleration_radius(zonotope([[2.0, 0.0], [0.0, 1.0]], [0.5, 0.0]))
    1.0
    """
    return max(0.0, signed_margin(polytope, point))


def directional_capability(polytope: Zonotope, direction: ArrayLike) -> float | None:
    """The largest ``t`` with ``t * d`` in the polytope, for the unit vector ``d``.

    For case study B this is the maximum acceleration achievable along ``d``
    (e.g. leftward, d = [-1, 0]) from the end-effector.  It is negative when
    the line through zero acceleration meets the polytope only behind the
    end-effector, and ``None`` when the line misses the polytope altogether.

    Parameters
    ----------
    polytope : Zonotope
    direction : (m,) array_like
        Any non-zero vector; it is normalized.

    Returns
    -------
    float or None
        In m/s^2.

    Examples
    --------
    >>> from dynmanip.zonotope import zonotope
    >>> round(directional_capability(zonotope([[1.0, 0.0], [0.0, 1.0]]), [1, 1]), 12)
    1.414213562373
    """
    d = check_direction("direction", direction, polytope.dim)
    a = polytope.normals @ d
    b = polytope.offsets
    tol = polytope.tolerance
    eps = 1e-12
    along = a > eps
    against = a < -eps
    if np.any(b[~(along | against)] < -tol):
        return None
    upper = float(np.min(b[along] / a[along])) if along.any() else np.inf
    lower = float(np.max(b[against] / a[against])) if against.any() else -np.inf
    if lower > upper + tol * (1.0 + abs(upper)):
        return None
    return upper


def empirical_beta(x_vel: ArrayLike, qd: ArrayLike) -> float:
    """The smallest beta with |x_vel| <= beta |qd|^2 over a sweep, Eq. (19).

    Parameters
    ----------
    x_vel : (k, m) array_like
        Velocity biases along the sweep.
    qd : (k, n) array_like
        The joint velocities that produced them; rows with qd = 0 are skipped.

    Returns
    -------
    float
        ``max_k |x_vel_k| / |qd_k|^2``.  Along a ray qd = w u the ratio is the
        same for every w > 0 because x_vel is quadratic in qd, which is why the
        paper finds Eq. (19) "holds with equality".
    """
    xv = np.atleast_2d(np.asarray(x_vel, dtype=float))
    v = np.atleast_2d(np.asarray(qd, dtype=float))
    if xv.shape[0] != v.shape[0]:
        raise ValueError(
            f"x_vel and qd must have the same number of rows, got {xv.shape[0]} and {v.shape[0]}"
        )
    if not (np.all(np.isfinite(xv)) and np.all(np.isfinite(v))):
        raise ValueError("x_vel and qd must be finite")
    speed2 = np.sum(v**2, axis=1)
    keep = speed2 > 0
    if not keep.any():
        raise ValueError("qd must contain at least one non-zero velocity")
    return float(np.max(np.linalg.norm(xv[keep], axis=1) / speed2[keep]))
