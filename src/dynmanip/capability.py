"""Capability measures on the acceleration polytope, for one state or a stack.

* :func:`acceleration_polytope` -- the zonotope of Eq. (12);
* :func:`signed_margin` and :func:`acceleration_radius` -- the largest ball
  around the end-effector's zero acceleration that fits in the polytope at
  this state (the paper's r*, footnote 1);
* :func:`directional_capability` -- the largest acceleration along a
  direction (case study B);
* :func:`empirical_beta` -- the constant of Eq. (19) along a velocity sweep.

Each measure is written once, for a stack of polytopes
(:func:`polytope_batch`, :func:`margin_batch`, :func:`directional_batch`);
the functions on one polytope call them with a stack of one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import check_direction, check_torque_limits, check_vector
from .dynamics import single_torque_to_acceleration
from .zonotope import MAX_DIM, Zonotope, ZonotopeBatch, distance_batch, zonotope_batch

__all__ = [
    "AccelerationPolytope",
    "acceleration_polytope",
    "signed_margin",
    "acceleration_radius",
    "distance_to_polytope",
    "directional_capability",
    "empirical_beta",
    "polytope_generators",
    "checked_polytope_generators",
    "polytope_batch",
    "ACCELERATION_RANGE",
    "out_of_range",
    "range_problem",
    "range_failure",
    "margin_batch",
    "directional_batch",
]


@dataclass(frozen=True)
class AccelerationPolytope(Zonotope):
    """The set of end-effector accelerations reachable with admissible torques, Eq. (12).

    A :class:`~dynmanip.zonotope.Zonotope` whose generators are the columns
    of ``J M^-1 L`` (L the half-range of the torque limits) and whose centre
    is ``x_bias + J M^-1 (tau_min + tau_max) / 2`` -- just ``x_bias`` for
    symmetric limits.  Units: m/s^2.
    """


ACCELERATION_RANGE = 1e100
"""Largest magnitude (m/s^2) of a generator or centre entry the geometry computes with.

The zonotope and distance computations multiply up to three such entries,
which stays finite below 1e100; likewise a polytope whose longest generator
is below ``1 / ACCELERATION_RANGE`` (but not zero) would lose its shape to
underflow.  No arm comes near either end (the paper's arm reaches about
1e2).  A polytope beyond them is refused with the input that put it there,
rather than answered with inf, NaN or a shape that is not its own."""


def out_of_range(gens: NDArray[np.float64], center: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Which polytopes of a stack leave the range the geometry computes in.

    ``gens (N, m, n)``, ``center (N, m)``: a generator or centre entry
    beyond :data:`ACCELERATION_RANGE`, a longest generator entry below its
    inverse (all-zero generators are a point, and fine), or a non-finite
    entry.  Returns ``(N,)`` booleans.
    """
    R = ACCELERATION_RANGE
    N = len(gens)
    if gens.size:  # one reduction without numpy's method wrappers; NaN propagates
        peak = np.maximum.reduce(abs(gens).reshape(N, -1), axis=1)
    else:
        peak = np.zeros(N)
    inside = (peak <= R) & ((peak >= 1.0 / R) | (peak == 0.0))
    if center.size:
        inside &= np.maximum.reduce(abs(center), axis=1) <= R
    return ~inside


def range_problem(
    gens: NDArray[np.float64],
    center: NDArray[np.float64],
    x_vel: NDArray[np.float64] | None = None,
    x_grav: NDArray[np.float64] | None = None,
) -> str:
    """Why one polytope (``gens (m, n)``, ``center (m,)``) is out of range, naming the input.

    ``x_vel`` and ``x_grav`` (m,), when known, tell a joint velocity that is
    too large from gravity or torque limits that are.
    """
    R = ACCELERATION_RANGE

    def peak(a) -> str:
        a = np.abs(a[np.isfinite(a)]) if np.isfinite(a).any() else np.array([np.inf])
        return f"{float(np.max(a, initial=0.0)):.3g}"

    limit = f"dynmanip computes accelerations from {1 / R:.0e} to {R:.0e} m/s^2"
    for name, part, why in (
        ("velocity bias x_vel", x_vel, "qd is too large"),
        ("gravity bias x_grav", x_grav, "gravity is too large"),
    ):
        if part is not None and not (np.abs(part) <= R).all():
            if np.isfinite(part).all():
                return f"{why}: the {name} reaches {peak(part)} m/s^2 ({limit})"
            return f"{why}: the {name} overflows"
    size = float(np.max(np.abs(gens), initial=0.0)) if np.isfinite(gens).all() else np.inf
    if size > R:
        return (
            "the torque limits are too large for this mass matrix: J M^-1 L reaches "
            f"{peak(gens)} m/s^2 ({limit}; check their units)"
        )
    if 0.0 < size < 1.0 / R:
        return (
            "the torque limits are too small for this mass matrix: J M^-1 L is at most "
            f"{size:.3g} m/s^2 ({limit}; check their units)"
        )
    return f"the centre of the acceleration polytope reaches {peak(center)} m/s^2 ({limit})"


def range_failure(
    gens: NDArray[np.float64],
    center: NDArray[np.float64],
    x_vel: NDArray[np.float64] | None = None,
    x_grav: NDArray[np.float64] | None = None,
) -> tuple[int, str] | None:
    """The first polytope of a stack out of range and why (:func:`range_problem`), or None.

    ``gens (N, m, n)``, ``center (N, m)``; ``x_vel``, ``x_grav (N, m)`` when known.
    """
    bad = out_of_range(gens, center)
    if not np.logical_or.reduce(bad, axis=None):
        return None
    i = int(np.flatnonzero(bad)[0])
    parts = [None if a is None else a[i] for a in (x_vel, x_grav)]
    return i, range_problem(gens[i], center[i], *parts)


def polytope_generators(
    JMinv: NDArray[np.float64],
    tau_min: NDArray[np.float64],
    tau_max: NDArray[np.float64],
    x_bias: NDArray[np.float64],
):
    """Generators ``J M^-1 L`` and centre of the polytopes of Eq. (12), on validated arrays.

    ``JMinv (..., m, n)``, limits ``(n,)`` (the same at every state) or
    ``(..., n)`` (per state, e.g. :meth:`dynmanip.actuators.ActuatorModel.limits`),
    ``x_bias (..., m)``; returns ``(G (..., m, n), center (..., m))`` with L
    the half-range of the limits and the centre shifted by the torque at the
    middle of the range.
    """
    # halves first: tau_max - tau_min overflows for limits near the largest float
    gens = JMinv * (0.5 * tau_max - 0.5 * tau_min)[..., None, :]
    mid = 0.5 * tau_min + 0.5 * tau_max
    if not mid.any():  # symmetric limits: the centre is the bias
        return gens, x_bias
    return gens, x_bias + (JMinv @ mid[..., None])[..., 0]


def checked_polytope_generators(
    JMinv: NDArray[np.float64],
    tau_min: NDArray[np.float64],
    tau_max: NDArray[np.float64],
    x_bias: NDArray[np.float64],
):
    """:func:`polytope_generators` of a stack ``JMinv (N, m, n)``, refused out of range.

    Raises
    ------
    ValueError
        If a polytope leaves :data:`ACCELERATION_RANGE`.
    """
    with np.errstate(over="ignore", invalid="ignore"):
        gens, center = polytope_generators(JMinv, tau_min, tau_max, x_bias)
    failure = range_failure(
        gens.reshape((-1, *gens.shape[-2:])), center.reshape(-1, center.shape[-1])
    )
    if failure is not None:
        raise ValueError(failure[1])
    return gens, center


def polytope_batch(
    JMinv: NDArray[np.float64],
    tau_min: NDArray[np.float64],
    tau_max: NDArray[np.float64],
    x_bias: NDArray[np.float64],
    *,
    vertices: bool = False,
    svd=None,
    norms=None,
) -> ZonotopeBatch:
    """The acceleration polytopes of a stack: validated ``JMinv (N, m, n)``, ``x_bias (N, m)``.

    Raises
    ------
    ValueError
        If a polytope leaves :data:`ACCELERATION_RANGE`.
    """
    gens, center = checked_polytope_generators(JMinv, tau_min, tau_max, x_bias)
    return zonotope_batch(gens, center, vertices=vertices, svd=svd, norms=norms)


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
        Task Jacobian, m in 1..6 (e.g. the 6-D spatial Jacobian).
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
    JMinv = single_torque_to_acceleration(J, M, "polytope")
    m, n = JMinv.shape
    if not 1 <= m <= MAX_DIM:
        raise ValueError(f"J must have 1 to {MAX_DIM} rows (task dimension), got {m}")
    lo, hi = check_torque_limits(n, tau_limits, tau_min=tau_min, tau_max=tau_max)
    bias = np.zeros(m) if x_bias is None else check_vector("x_bias", x_bias, m)
    return polytope_batch(JMinv[None], lo, hi, bias[None]).item(0, AccelerationPolytope)


# --------------------------------------------------------------------------- margins
def margin_batch(
    z: ZonotopeBatch, points: NDArray[np.float64] | None = None
) -> NDArray[np.float64]:
    """Signed distance from ``points`` (default: zero acceleration) to each polytope boundary.

    Positive inside (the radius of the largest ball centred at the point that
    fits in the polytope, ``min_i (d_i - n_i . p)``), 0 on the boundary (within
    the polytope's tolerance), negative outside (minus the Euclidean distance,
    in closed form for polytopes in generic position).  A flat polytope has no
    interior, so its margin is never positive.  Shape (N,).
    """
    gaps = z.offsets if points is None else z.offsets - np.einsum("nfm,nm->nf", z.normals, points)
    slack = np.fmin.reduce(gaps, axis=1, initial=np.inf)  # fmin: the NaN padding is ignored
    full = z.rank == z.dim
    inside = full & (slack > z.tolerance)
    if np.logical_and.reduce(inside):  # every state inside (also true of an empty stack)
        return slack
    margin = np.where(inside, slack, 0.0)
    away = np.flatnonzero(~inside & ~(full & (slack >= -z.tolerance)))
    if away.size:
        margin[away] = 0.0 - distance_batch(z, points, away)  # 0.0 - 0.0 is +0.0, never -0.0
    return margin


def _one(polytope: Zonotope, point: ArrayLike | None):
    p = None if point is None else check_vector("point", point, polytope.dim)[None]
    return ZonotopeBatch.of(polytope), p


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
    return float(margin_batch(*_one(polytope, point))[0])


def distance_to_polytope(polytope: Zonotope, point: ArrayLike | None = None) -> float:
    """Euclidean distance from ``point`` (default: the origin) to the polytope; 0 inside.

    Solved exactly as the box-constrained least-squares problem
    ``min |c + G s - p|`` over ``|s|_inf <= 1`` (bounded-variable least
    squares) when the point lies outside.

    Parameters
    ----------
    polytope : Zonotope
    point : (m,) array_like, optional
        Defaults to the origin (zero acceleration).

    Returns
    -------
    float
    """
    return max(0.0, -signed_margin(polytope, point))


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


# ------------------------------------------------------------------ directional
def directional_batch(
    normals: NDArray[np.float64],
    offsets: NDArray[np.float64],
    tolerance: NDArray[np.float64],
    d: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Largest ``t`` with ``t d`` in each polytope ``normals @ x <= offsets``; NaN where none.

    ``normals (N, F, m)``, ``offsets (N, F)`` (NaN rows ignored), a unit ``d``.
    The line ``t d`` misses a polytope when a facet parallel to ``d`` excludes
    it or the interval of ``t`` is empty.  Shape (N,).
    """
    valid = ~np.isnan(offsets)
    a = normals @ d
    b = offsets
    tol = tolerance[:, None]
    eps = 1e-12
    along = valid & (a > eps)
    against = valid & (a < -eps)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # masked below
        ratio = b / a
    miss = np.any(valid & ~along & ~against & (b < -tol), axis=1)
    upper = np.min(np.where(along, ratio, np.inf), axis=1)
    lower = np.max(np.where(against, ratio, -np.inf), axis=1)
    with np.errstate(invalid="ignore"):  # inf - inf where a polytope has no facet along d
        miss |= lower > upper + tolerance * (1.0 + np.abs(upper))
    return np.where(miss, np.nan, upper)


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
    t = directional_batch(
        polytope.normals[None], polytope.offsets[None], np.array([polytope.tolerance]), d
    )[0]
    return None if np.isnan(t) else float(t)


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
