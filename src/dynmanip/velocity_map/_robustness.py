"""The velocity-bias map: how joint velocity moves the acceleration polytope.

The paper closes with an open question: an analogue of the manipulability
ellipsoid "that describes the way arbitrary joint-space velocities are mapped
to displacements of the acceleration polytope", and suggests using Eq. (19)
for "a velocity threshold, below which velocity effects can be safely
ignored".  This module answers it with exact, a priori quantities at a
configuration ``q``:

* **H_k(q)** -- the velocity bias of Eq. (6) is exactly a quadratic form in
  ``qd``: ``x_vel_k(q, qd) = qd^T H_k(q) qd`` with ``H_k`` symmetric
  (:func:`velocity_hessians`).  The polytope's *shape* (J M^-1 L) does not
  depend on ``qd``; velocity only translates it by ``x_vel``.
* **the tight beta(q)** of Eq. (19), ``max_{|qd|=1} |x_vel|``, with a
  certified upper bound and the joint velocity that attains it
  (:func:`tight_beta`, :func:`velocity_map`);
* **the velocity-bias set** ``{x_vel(q, qd) : |qd| <= 1}`` and its boundary
  (:func:`velocity_bias_set`) -- the "velocity manipulability" picture;
* **the velocity-robust acceleration radius** ``r*(q, v)``, the largest ball
  around zero acceleration inside the polytope for *every* ``|qd| <= v``,
  exact from the facets, with the **safe speed** and the **zero speed**
  (:func:`velocity_robustness`);
* :func:`robustness_along` -- the a priori bound against the a posteriori
  ``r*`` along any sequence of states.

Everything but :func:`velocity_hessians`, :func:`velocity_analysis` and
:func:`robustness_along` takes plain arrays; those three take a
:class:`~dynmanip.robot.Robot` (or anything with its ``mass_matrix``,
``jacobian``, ``coriolis``, ``jdot_qdot`` and ``gravity_torque`` methods).
See ``docs/velocity-map.md`` for the mathematics.

Units: ``H`` in m/s^2 per (rad/s)^2 (or per unit of the scaled velocity
when a ``qd_scale`` is used), speeds in rad/s, accelerations in m/s^2.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import check_direction, check_matrix, check_torque_limits, check_vector
from .capability import AccelerationPolytope, acceleration_polytope, acceleration_radius
from .dynamics import gravity_bias, torque_to_acceleration
from .zonotope import zonotope

__all__ = [
    "DirectionalDisplacement",
    "TightBeta",
    "VelocityMap",
    "VelocityBiasSet",
    "VelocityRobustness",
    "VelocityAnalysis",
    "RobustnessAlongStates",
    "polarize_quadratic",
    "velocity_hessians",
    "scale_hessians",
    "x_vel_from_hessians",
    "directional_displacement",
    "tight_beta",
    "velocity_map",
    "velocity_bias_set",
    "velocity_robustness",
    "velocity_analysis",
    "robustness_along",
    "robust_polygon",
    "plot_velocity_bias_set",
    "plot_velocity_manipulability",
    "plot_robust_radius",
]

BETA_RTOL = 1e-7
"""Default relative gap between the certified upper bound on beta and the attained value."""


# --------------------------------------------------------------------------- H_k
def check_hessians(H: ArrayLike, *, name: str = "H") -> NDArray[np.float64]:
    """Return ``H`` as a finite (m, n, n) float64 stack of symmetric matrices, m in 1..3.

    Raises
    ------
    ValueError
        If ``H`` is not 3-D with square symmetric slices (relative asymmetry
        above 1e-8), has m outside 1..3, or is not finite.
    """
    try:
        arr = np.array(H, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric, got {H!r}") from exc
    if arr.ndim != 3 or arr.shape[1] != arr.shape[2] or arr.shape[1] == 0:
        raise ValueError(f"{name} must have shape (m, n, n), got {arr.shape}")
    if arr.shape[0] not in (1, 2, 3):
        raise ValueError(f"{name} must have 1, 2 or 3 task rows m, got {arr.shape[0]}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must contain only finite numbers")
    asym = np.abs(arr - arr.transpose(0, 2, 1)).max()
    if asym > 1e-8 * max(1.0, float(np.abs(arr).max())):
        raise ValueError(f"{name} must be symmetric in its last two axes (asymmetry {asym:.3g})")
    return 0.5 * (arr + arr.transpose(0, 2, 1))


def polarize_quadratic(func: Callable[[NDArray[np.float64]], ArrayLike], n: int):
    """The symmetric matrices of a vector of quadratic forms, by polarization.

    For ``func(x)_k = x^T H_k x`` (exactly quadratic, no linear or constant
    part), ``H_k[i, i] = func(e_i)_k`` and
    ``H_k[i, j] = (func(e_i + e_j)_k - func(e_i)_k - func(e_j)_k) / 2``.
    This is an identity, not a finite-difference approximation: the only
    error is floating-point round-off.  Uses ``n (n + 1) / 2`` evaluations.

    Parameters
    ----------
    func : callable
        ``func(x)`` with ``x`` of shape (n,), returning shape (m,).
    n : int
        Dimension of ``x``.

    Returns
    -------
    H : (m, n, n) ndarray

    Examples
    --------
    >>> H = polarize_quadratic(lambda x: [x[0] * x[1], x[0] ** 2 - 3 * x[1] ** 2], 2)
    >>> H.tolist()
    [[[0.0, 0.5], [0.5, 0.0]], [[1.0, 0.0], [0.0, -3.0]]]
    """
    if not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n must be a positive integer, got {n!r}")
    eye = np.eye(n)
    diag = [np.asarray(func(eye[i]), dtype=float).reshape(-1) for i in range(n)]
    m = diag[0].size
    H = np.zeros((m, n, n))
    for i in range(n):
        H[:, i, i] = diag[i]
        for j in range(i + 1, n):
            pair = np.asarray(func(eye[i] + eye[j]), dtype=float).reshape(-1)
            H[:, i, j] = H[:, j, i] = 0.5 * (pair - diag[i] - diag[j])
    return H


def velocity_hessians(robot, q: ArrayLike) -> NDArray[np.float64]:
    """The matrices H_k(q) with ``x_vel_k(q, qd) = qd^T H_k(q) qd`` exactly, shape (m, n, n).

    .. math:: \\ddot{x}_{vel} = -J M^{-1} C(q, \\dot q) + \\dot J \\dot q
              = [\\dot q^T H_k(q) \\dot q]_k \\qquad (6)

    Both terms of Eq. (6) are exact quadratic forms in ``qd``:
    ``C_j = qd^T Gamma_j(q) qd`` (Christoffel symbols) and
    ``(J_dot qd)_k = qd^T (d^2 x_k / dq^2) qd``, so
    ``H_k = d^2 x_k/dq^2 - sum_j (J M^-1)_kj Gamma_j`` (symmetrized).  It is
    computed by :func:`polarize_quadratic` of the robot's own ``x_vel``, so it
    agrees with :func:`~dynmanip.dynamics.velocity_bias` to round-off for
    every ``qd``.

    Parameters
    ----------
    robot : Robot
        Needs ``n``, ``jacobian``, ``mass_matrix``, ``coriolis`` and ``jdot_qdot``.
    q : (n,) array_like
        Configuration.

    Returns
    -------
    H : (m, n, n) ndarray
        Symmetric; units m/s^2 per (rad/s)^2.

    Examples
    --------
    >>> from dynmanip.robot import chiacchio3
    >>> H = velocity_hessians(chiacchio3(), [1.5708, -1.5708, -1.5708])
    >>> x_vel_from_hessians(H, [1, 1, 1]).round(3).tolist()
    [1.072, 3.697]
    """
    q = check_vector("q", q, robot.n)
    JMinv = torque_to_acceleration(robot.jacobian(q), robot.mass_matrix(q))

    def x_vel(qd: NDArray[np.float64]) -> NDArray[np.float64]:
        return -JMinv @ robot.coriolis(q, qd) + robot.jdot_qdot(q, qd)

    return polarize_quadratic(x_vel, robot.n)


def scale_hessians(H: ArrayLike, qd_scale: ArrayLike) -> NDArray[np.float64]:
    """Express H in the scaled velocity ``w`` with ``qd = diag(qd_scale) w``.

    Returns ``D H_k D`` with ``D = diag(qd_scale)``, so that
    ``x_vel = w^T (D H_k D) w``; ``|w| <= 1`` is then the ellipsoid of joint
    velocities inscribed in the box ``|qd_i| <= qd_scale_i`` (per-joint
    velocity limits).  Shape (m, n, n).
    """
    H = check_hessians(H)
    s = check_vector("qd_scale", qd_scale, H.shape[1])
    if np.any(s <= 0):
        raise ValueError(f"qd_scale must be positive, got {s.tolist()}")
    return H * s[None, :, None] * s[None, None, :]


def x_vel_from_hessians(H: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]:
    """``x_vel_k = qd^T H_k qd`` for one velocity (n,) -> (m,) or many (..., n) -> (..., m)."""
    H = np.asarray(H, dtype=float)
    qd = np.asarray(qd, dtype=float)
    if qd.shape[-1] != H.shape[-1]:
        raise ValueError(f"qd must have {H.shape[-1]} entries in its last axis, got {qd.shape}")
    return np.einsum("kij,...i,...j->...k", H, qd, qd)


def _combine(H: NDArray[np.float64], u: NDArray[np.float64]) -> NDArray[np.float64]:
    """``sum_k u_k H_k`` for u (m,) -> (n, n) or (N, m) -> (N, n, n)."""
    return np.tensordot(u, H, axes=([-1], [0]))


# ------------------------------------------------------------- directional extremes
@dataclass(frozen=True)
class DirectionalDisplacement:
    """Extremes of the polytope displacement along one task direction over unit ``qd``.

    ``direction . x_vel(qd) = qd^T (sum_k d_k H_k) qd``, so its extremes over
    ``|qd| = 1`` are the extreme eigenvalues of ``sum_k d_k H_k`` and the
    joint velocities that reach them are the eigenvectors (defined up to sign:
    ``x_vel(-qd) = x_vel(qd)``).

    Attributes
    ----------
    direction : (m,) ndarray
        Unit task direction d.
    max, min : float
        Largest and smallest ``d . x_vel`` over unit ``qd``, m/s^2 per (rad/s)^2.
    qd_max, qd_min : (n,) ndarray
        Unit joint velocities attaining them.
    """

    direction: NDArray[np.float64]
    max: float
    qd_max: NDArray[np.float64]
    min: float
    qd_min: NDArray[np.float64]


def directional_displacement(H: ArrayLike, direction: ArrayLike) -> DirectionalDisplacement:
    """The joint velocities that displace the polytope most (and least) along ``direction``.

    Parameters
    ----------
    H : (m, n, n) array_like
    direction : (m,) array_like
        Non-zero task direction (normalized here).

    Returns
    -------
    DirectionalDisplacement

    Examples
    --------
    >>> d = directional_displacement([[[1.0, 0.0], [0.0, -2.0]]], [1.0])
    >>> d.max, d.min, abs(d.qd_min).tolist()
    (1.0, -2.0, [0.0, 1.0])
    """
    H = check_hessians(H)
    d = check_direction("direction", direction, H.shape[0])
    w, V = np.linalg.eigh(_combine(H, d))
    return DirectionalDisplacement(d, float(w[-1]), V[:, -1].copy(), float(w[0]), V[:, 0].copy())


# ------------------------------------------------------------------- tight beta
@dataclass(frozen=True)
class TightBeta:
    """The tight constant of Eq. (19) at one configuration.

    Attributes
    ----------
    beta : float
        ``max_{|qd|=1} |x_vel(qd)|``, attained by ``qd`` below (a lower bound
        that is exact to round-off; see ``upper``).
    upper : float
        Certified upper bound on the true maximum (branch and bound over the
        sphere of task directions); ``beta <= true <= upper``.
    qd : (n,) ndarray
        A unit joint velocity with ``|x_vel(qd)| = beta`` (up to sign).
    direction : (m,) ndarray
        Unit direction of ``x_vel(qd)`` (zeros when beta = 0).
    evaluations : int
        Number of symmetric eigenproblems solved.
    """

    beta: float
    upper: float
    qd: NDArray[np.float64]
    direction: NDArray[np.float64]
    evaluations: int

    @property
    def gap(self) -> float:
        """Relative width of the certificate, ``upper / beta - 1`` (0 when beta = 0)."""
        return 0.0 if self.beta == 0 else self.upper / self.beta - 1.0


def _initial_cells(m: int, per_side: int):
    """Square cells of the cube surface ``|p|_inf = 1`` in R^m.

    Returns face axis (N,), face sign (N,), lower corner in the face
    coordinates (N, m-1) and side length (N,).
    """
    ticks = -1.0 + 2.0 * np.arange(per_side) / per_side
    grid = np.array(np.meshgrid(*([ticks] * (m - 1)), indexing="ij")).reshape(m - 1, -1).T
    faces = [(a, s) for a in range(m) for s in (1.0, -1.0)]
    axes = np.repeat([a for a, _ in faces], len(grid))
    signs = np.repeat([s for _, s in faces], len(grid))
    corners = np.tile(grid, (len(faces), 1))
    return axes, signs, corners, np.full(len(axes), 2.0 / per_side)


def _embed(axes, signs, y, m: int) -> NDArray[np.float64]:
    """Cube-surface points from face coordinates: y (N, K, m-1) -> p (N, K, m)."""
    p = np.empty(y.shape[:-1] + (m,))
    for a in range(m):
        rows = np.flatnonzero(axes == a)
        others = [b for b in range(m) if b != a]
        block = np.empty((len(rows),) + y.shape[1:-1] + (m,))
        block[..., others] = y[rows]
        block[..., a] = signs[rows].reshape((-1,) + (1,) * (y.ndim - 2))
        p[rows] = block
    return p


def _ascent(H, u, iters: int = 500):
    """Monotone ascent for max_u lambda_max(H(u)): u <- x_vel(v) / |x_vel(v)|.

    f(u) = lambda_max(sum u_k H_k) is convex with (sub)gradient x_vel(v), v
    the top eigenvector, so f(u_new) >= u_new . x_vel(v) = |x_vel(v)| >=
    u . x_vel(v) = f(u): the value never goes down.
    """
    best, best_v, best_x = -np.inf, None, None
    for _ in range(iters):
        _, V = np.linalg.eigh(_combine(H, u))
        v = V[:, -1]
        x = x_vel_from_hessians(H, v)
        nx = float(np.linalg.norm(x))
        if nx == 0.0 or nx <= best * (1.0 + 4e-16):
            break
        best, best_v, best_x = nx, v, x
        u = x / nx
    return best, best_v, best_x


def tight_beta(
    H: ArrayLike, *, rtol: float = BETA_RTOL, max_evaluations: int = 400_000
) -> TightBeta:
    """The tight beta(q) of Eq. (19): ``max_{|qd| = 1} |x_vel(q, qd)|``, certified.

    .. math:: \\beta(q) = \\max_{\\|\\dot q\\|=1} \\|\\ddot x_{vel}\\|
              = \\max_{\\|u\\|=1} \\lambda_{max}\\Big(\\sum_k u_k H_k\\Big) \\qquad (19)

    (swap the maxima in ``max_qd max_u u . x_vel(qd)``).  The function
    ``f(p) = lambda_max(sum_k p_k H_k)`` is convex and positively homogeneous
    on R^m, and every unit direction is ``u = p / |p|`` for a point p of the
    cube surface ``|p|_inf = 1``.  On a square cell of a cube face (face
    coordinates y, ``|p| = sqrt(1 + |y|^2)``) convexity bounds ``f(p)`` by the
    affine interpolation of its corner values, and ``|p|`` is bounded below
    by its tangent plane at the cell centre; the ratio of two affine
    functions peaks at a corner, so

    .. math:: \\max_{u \\in \\text{cell}} f(u) \\le
              \\max_{\\text{corners } c} f(p_c) / T(p_c),

    with T the tangent plane -- a bound within O(side^2) of the corner
    values.  A branch and bound splits every cell whose bound exceeds the best
    value attained so far by more than ``rtol`` and discards the others; the
    attained value is polished by a monotone ascent.  The result is a pair
    ``beta <= true maximum <= upper``.  For m = 2 the cells are intervals of
    the square's edges (a search over an angle), for m = 3 squares of the
    cube's faces (over the sphere); m = 1 is closed form.

    Parameters
    ----------
    H : (m, n, n) array_like
        Velocity Hessians (e.g. :func:`velocity_hessians`).
    rtol : float
        Target relative gap between ``upper`` and ``beta``.
    max_evaluations : int
        Budget of eigenproblems; if it runs out (e.g. a maximum that is flat
        over a whole region of directions), ``upper`` reports the bound reached.

    Returns
    -------
    TightBeta

    Examples
    --------
    >>> b = tight_beta([[[2.0, 0.0], [0.0, -1.0]], [[0.0, 1.0], [1.0, 0.5]]])
    >>> round(b.beta, 9), b.gap < 1e-7
    (2.0, True)
    """
    H = check_hessians(H)
    if not (0 < rtol < 1):
        raise ValueError(f"rtol must lie in (0, 1), got {rtol!r}")
    m, n = H.shape[0], H.shape[1]
    if not np.any(H):
        return TightBeta(0.0, 0.0, np.eye(n)[0], np.zeros(m), 0)
    if m == 1:
        w, V = np.linalg.eigh(H[0])
        k = 0 if -w[0] > w[-1] else -1
        beta = float(abs(w[k]))
        return TightBeta(beta, beta, V[:, k].copy(), np.array([np.sign(w[k])]), 1)

    axes, signs, lo, side = _initial_cells(m, {2: 64, 3: 8}[m])
    kids = np.array(np.meshgrid(*([[0.0, 1.0]] * (m - 1)), indexing="ij")).reshape(m - 1, -1).T
    best, best_v, best_x = 0.0, None, None
    settled, evaluations, level = 0.0, 0, 0
    while len(axes):
        y = lo[:, None, :] + side[:, None, None] * kids[None]  # corners (N, K, m-1)
        p = _embed(axes, signs, y, m)
        w, V = np.linalg.eigh(_combine(H, p))
        evaluations += p.shape[0] * p.shape[1]
        g, vecs = w[..., -1], V[..., -1]
        xs = x_vel_from_hessians(H, vecs)
        norms = np.linalg.norm(xs, axis=-1)
        i, k = np.unravel_index(int(np.argmax(norms)), norms.shape)
        if norms[i, k] > best:
            best, best_v, best_x = float(norms[i, k]), vecs[i, k], xs[i, k]
        if level < 3:  # polish from the best corners of the first levels
            ranked = np.argsort((g / np.linalg.norm(p, axis=-1)).ravel())[::-1][:4]
            for flat_idx in ranked:
                u = p.reshape(-1, m)[flat_idx]
                val, v, x = _ascent(H, u / np.linalg.norm(u))
                if val > best:
                    best, best_v, best_x = val, v, x
        yc = lo + 0.5 * side[:, None]
        hc = np.sqrt(1.0 + np.sum(yc**2, axis=1))
        tangent = hc[:, None] + np.einsum("nj,nkj->nk", yc / hc[:, None], y - yc[:, None, :])
        bound = np.max(g / tangent, axis=1)
        live = bound > best * (1.0 + rtol)
        done = (bound > best) & ~live
        if done.any():
            settled = max(settled, float(bound[done].max()))
        if not live.any():
            break
        if evaluations + len(kids) ** 2 * int(live.sum()) > max_evaluations:
            settled = max(settled, float(bound[live].max()))
            break
        axes, signs, lo, half = axes[live], signs[live], lo[live], side[live] / 2.0
        axes, signs = np.repeat(axes, len(kids)), np.repeat(signs, len(kids))
        lo = (
            np.repeat(lo, len(kids), axis=0)
            + np.tile(kids, (len(half), 1)) * np.repeat(half, len(kids))[:, None]
        )
        side = np.repeat(half, len(kids))
        level += 1
    direction = best_x / np.linalg.norm(best_x)
    return TightBeta(best, max(best, settled), np.asarray(best_v).copy(), direction, evaluations)


# ------------------------------------------------------------------- velocity map
@dataclass(frozen=True)
class VelocityMap:
    """The velocity-bias map at one configuration: how qd moves the polytope.

    Attributes
    ----------
    H : (m, n, n) ndarray
        ``x_vel_k = qd^T H_k qd`` (in the scaled velocity if a ``qd_scale``
        was applied), m/s^2 per (rad/s)^2.
    beta : TightBeta
        Tight constant of Eq. (19) and the joint velocity attaining it.
    axes : list of DirectionalDisplacement
        One per task axis k: the unit ``qd`` that displace the polytope most
        along +e_k (eigenvector of the largest eigenvalue of H_k) and along
        -e_k (smallest eigenvalue).
    """

    H: NDArray[np.float64]
    beta: TightBeta
    axes: list = field(default_factory=list)

    @property
    def m(self) -> int:
        """Task dimension."""
        return int(self.H.shape[0])

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.H.shape[1])

    def x_vel(self, qd: ArrayLike) -> NDArray[np.float64]:
        """``x_vel`` at ``qd`` (n,) or (..., n), shape (m,) or (..., m)."""
        return x_vel_from_hessians(self.H, qd)

    def displacement(self, direction: ArrayLike) -> DirectionalDisplacement:
        """Extremes of ``direction . x_vel`` over unit qd; see :func:`directional_displacement`."""
        return directional_displacement(self.H, direction)


def velocity_map(H: ArrayLike, *, rtol: float = BETA_RTOL) -> VelocityMap:
    """Summarize the velocity Hessians: tight beta and the extreme directions per task axis.

    Parameters
    ----------
    H : (m, n, n) array_like
    rtol : float
        Relative gap of the beta certificate.

    Returns
    -------
    VelocityMap
    """
    H = check_hessians(H)
    eye = np.eye(H.shape[0])
    axes = [directional_displacement(H, eye[k]) for k in range(H.shape[0])]
    return VelocityMap(H=H, beta=tight_beta(H, rtol=rtol), axes=axes)


# ---------------------------------------------------------------- velocity-bias set
@dataclass(frozen=True)
class VelocityBiasSet:
    """The set ``{x_vel(qd) : |qd| <= speed}`` through its support function.

    Its convex hull is ``{x : u . x <= h(u) for all unit u}`` with the exact
    support function

    .. math:: h(u) = \\mathrm{speed}^2 \\max\\big(0,
              \\lambda_{max}(\\textstyle\\sum_k u_k H_k)\\big),

    and the support point in direction u is ``x_vel(speed * v)`` with ``v``
    the top eigenvector (or 0 when the eigenvalue is negative).  For
    ``m <= 2`` the set *equals* its hull (it is convex for every n); for
    ``m = 3`` it may not (see ``docs/velocity-map.md``), and ``boundary``
    traces the hull.

    Attributes
    ----------
    speed : float
        Radius of the joint-velocity ball, rad/s (or scaled units).
    directions : (K, m) ndarray
        Unit directions u at which the support is evaluated.
    support : (K,) ndarray
        h(u), m/s^2.
    boundary : (K, m) ndarray
        Support points, on the boundary of the hull; for m = 2 ordered
        counter-clockwise (a closed polygon without repeating the first point).
    qd : (K, n) ndarray
        Joint velocities (norm ``speed``, or 0) that produce the boundary points.
    faces : (F, 3) int ndarray
        For m = 3, triangles of ``boundary`` indices (outward orientation);
        empty for m = 2.
    convex : bool
        True when the set is known to equal its convex hull (m <= 2).
    H : (m, n, n) ndarray
    """

    speed: float
    directions: NDArray[np.float64]
    support: NDArray[np.float64]
    boundary: NDArray[np.float64]
    qd: NDArray[np.float64]
    faces: NDArray[np.int64]
    convex: bool
    H: NDArray[np.float64]

    @property
    def dim(self) -> int:
        """Task dimension m."""
        return int(self.boundary.shape[1])

    def support_function(self, direction: ArrayLike) -> float:
        """Exact support ``max over the set of direction . x`` for any (m,) direction."""
        d = check_vector("direction", direction, self.dim)
        lam = float(np.linalg.eigvalsh(_combine(self.H, d))[-1])
        return self.speed**2 * max(0.0, lam)


def _sphere_directions(num: int) -> NDArray[np.float64]:
    """About ``num`` quasi-uniform unit vectors in R^3 (Fibonacci lattice)."""
    k = np.arange(num) + 0.5
    z = 1.0 - 2.0 * k / num
    r = np.sqrt(1.0 - z**2)
    phi = np.pi * (3.0 - math.sqrt(5.0)) * k
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def velocity_bias_set(H: ArrayLike, *, speed: float = 1.0, num: int = 720) -> VelocityBiasSet:
    """Boundary of the velocity-bias set ``{x_vel(qd) : |qd| <= speed}`` for plotting.

    Parameters
    ----------
    H : (m, n, n) array_like
        m = 2 or 3.
    speed : float
        Joint speed bound, >= 0.  The set scales with ``speed**2``.
    num : int
        Number of support directions (angles for m = 2, sphere points for m = 3).

    Returns
    -------
    VelocityBiasSet

    Examples
    --------
    >>> S = velocity_bias_set([[[1.0, 0.0], [0.0, -1.0]], [[0.0, 1.0], [1.0, 0.0]]], num=8)
    >>> np.round(S.support, 12).tolist()   # the unit disc
    [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
    """
    H = check_hessians(H)
    m = H.shape[0]
    if m not in (2, 3):
        raise ValueError(f"velocity_bias_set draws m = 2 or 3 task dimensions, got m = {m}")
    speed = float(speed)
    if not math.isfinite(speed) or speed < 0:
        raise ValueError(f"speed must be a finite non-negative number, got {speed!r}")
    if int(num) < 8:
        raise ValueError(f"num must be at least 8, got {num!r}")
    num = int(num)
    if m == 2:
        t = 2.0 * np.pi * np.arange(num) / num
        U = np.column_stack([np.cos(t), np.sin(t)])
    else:
        U = _sphere_directions(num)
    w, V = np.linalg.eigh(_combine(H, U))
    lam, vecs = w[:, -1], V[:, :, -1]
    positive = lam > 0
    qd = np.where(positive[:, None], speed * vecs, 0.0)
    boundary = x_vel_from_hessians(H, qd)
    support = speed**2 * np.maximum(lam, 0.0)
    faces = np.zeros((0, 3), dtype=np.int64)
    if m == 3:
        from scipy.spatial import ConvexHull

        tri = ConvexHull(U).simplices
        # orient outward on the direction sphere (the hull of U is star-shaped about 0)
        a, b, c = U[tri[:, 0]], U[tri[:, 1]], U[tri[:, 2]]
        flip = np.einsum("ij,ij->i", np.cross(b - a, c - a), a + b + c) < 0
        tri[flip] = tri[flip][:, ::-1]
        faces = tri.astype(np.int64)
    return VelocityBiasSet(
        speed=speed,
        directions=U,
        support=support,
        boundary=boundary,
        qd=qd,
        faces=faces,
        convex=m <= 2,
        H=H,
    )


# ------------------------------------------------------------ robust radius
@dataclass(frozen=True)
class VelocityRobustness:
    """Velocity-robust acceleration radius, safe speed and zero speed at a configuration.

    With the stationary polytope ``P0 = {x : n_i . x <= d_i}`` (gravity
    bias only), the polytope at ``qd`` is ``P0 + x_vel(qd)``: same normals,
    offsets ``d_i + n_i . x_vel(qd)``.  Over ``|qd| <= v`` the worst offset of
    facet i is ``d_i + v^2 min(0, lambda_i)`` with ``lambda_i`` the smallest
    eigenvalue of ``N_i = sum_k n_ik H_k``, so

    .. math:: r^*(q, v) = \\max\\Big(0, \\min_i \\big[d_i + v^2 \\min(0, \\lambda_i)\\big]\\Big).

    Attributes
    ----------
    normals : (f, m) ndarray
        Unit facet normals of the polytope (independent of qd).
    offsets : (f,) ndarray
        Facet offsets d_i of the stationary polytope, m/s^2.
    facet_eigenvalues : (f,) ndarray
        lambda_i = lambda_min(N_i): the fastest rate (per (rad/s)^2) at which
        velocity can pull facet i towards zero acceleration (negative) --
        non-negative means no velocity moves it inwards.
    facet_qd : (f, n) ndarray
        Unit joint velocities attaining lambda_i (the worst direction per facet).
    stationary_radius : float
        r*(q, 0), the acceleration radius at rest, m/s^2.
    fraction : float
        Fraction of the stationary radius that the safe speed preserves.
    safe_speed : float
        Largest v with ``r*(q, v) >= fraction * r*(q, 0)``, rad/s (inf when
        no velocity reduces the radius; 0 when the stationary radius is 0).
    zero_speed : float
        Smallest v with ``r*(q, v) = 0`` (inf / 0 likewise).
    flat : bool
        True for a rank-deficient polytope (no interior, every radius 0).
    """

    normals: NDArray[np.float64]
    offsets: NDArray[np.float64]
    facet_eigenvalues: NDArray[np.float64]
    facet_qd: NDArray[np.float64]
    stationary_radius: float
    fraction: float
    safe_speed: float
    zero_speed: float
    flat: bool

    def _speeds(self, speed) -> NDArray[np.float64]:
        v = np.asarray(speed, dtype=float)
        if not np.all(np.isfinite(v)) or np.any(v < 0):
            raise ValueError(f"speed must be finite and non-negative, got {speed!r}")
        return v

    def radius(self, speed: ArrayLike) -> float | NDArray[np.float64]:
        """r*(q, v): the largest ball around 0 inside the polytope for every ``|qd| <= v``.

        ``speed`` may be a scalar (returns float) or an array (same shape).
        Non-increasing in v.
        """
        v = self._speeds(speed)
        if self.flat:
            out = np.zeros_like(v)
        else:
            worst = self.offsets + np.multiply.outer(v**2, np.minimum(0.0, self.facet_eigenvalues))
            out = np.maximum(0.0, worst.min(axis=-1))
        return float(out) if out.ndim == 0 else out

    def radius_at_speed(self, speed: ArrayLike) -> float | NDArray[np.float64]:
        """The largest ball inside the polytope for every ``qd`` with ``|qd|`` exactly v.

        ``max(0, min_i [d_i + v^2 lambda_i])``, which equals
        ``min over |qd| = v of r*(q, qd)``; ``radius(v) = min(radius_at_speed(v),
        stationary_radius)``.  It can exceed the stationary radius when every
        velocity pushes the binding facet outwards.
        """
        v = self._speeds(speed)
        if self.flat:
            out = np.zeros_like(v)
        else:
            worst = self.offsets + np.multiply.outer(v**2, self.facet_eigenvalues)
            out = np.maximum(0.0, worst.min(axis=-1))
        return float(out) if out.ndim == 0 else out

    def robust_offsets(self, speed: float) -> NDArray[np.float64]:
        """Offsets of the velocity-robust polytope ``∩_{|qd|<=v} (P0 + x_vel(qd))``, shape (f,).

        The intersection of all translates is exactly
        ``{x : n_i . x <= d_i + v^2 min(0, lambda_i)}``: the accelerations
        available whatever the joint velocity of norm at most v.
        """
        v = float(self._speeds(speed))
        return self.offsets + v**2 * np.minimum(0.0, self.facet_eigenvalues)

    def worst_qd(self, speed: float) -> NDArray[np.float64]:
        """A joint velocity with ``|qd| <= v`` whose polytope has radius ``radius(v)``, (n,)."""
        v = float(self._speeds(speed))
        worst = self.robust_offsets(v)
        i = int(np.argmin(worst))
        if self.facet_eigenvalues[i] >= 0 or v == 0:
            return np.zeros(self.facet_qd.shape[1])
        return v * self.facet_qd[i]

    def safe_speed_for(self, fraction: float) -> float:
        """Largest v with ``r*(q, v) >= fraction * r*(q, 0)`` (closed form per facet).

        For facet i with ``lambda_i < 0`` the condition
        ``d_i + v^2 lambda_i >= c`` gives ``v <= sqrt((d_i - c) / -lambda_i)``;
        the safe speed is the smallest of these (inf if there is none).
        ``fraction = 0`` gives the zero speed.
        """
        fraction = float(fraction)
        if not (0.0 <= fraction <= 1.0):
            raise ValueError(f"fraction must lie in [0, 1], got {fraction!r}")
        return _speed_for(self, fraction)


def _speed_for(rob: VelocityRobustness, fraction: float) -> float:
    return _closed_form_speed(
        rob.offsets, rob.facet_eigenvalues, rob.stationary_radius, rob.flat, fraction
    )


def _closed_form_speed(offsets, lam, r0: float, flat: bool, fraction: float) -> float:
    """Largest v with min_i [d_i + v^2 min(0, lambda_i)] >= fraction * r0, per facet."""
    if flat or r0 <= 0.0:
        return 0.0
    inward = lam < -_eig_tol(lam)
    if not inward.any():
        return math.inf
    gaps = np.maximum(offsets[inward] - fraction * r0, 0.0)
    return float(np.sqrt(gaps / -lam[inward]).min())


def _eig_tol(lam: NDArray[np.float64]) -> float:
    return 1e-12 * max(1.0, float(np.abs(lam).max(initial=0.0)))


def velocity_robustness(
    J: ArrayLike,
    M: ArrayLike,
    H: ArrayLike,
    tau_limits: ArrayLike | None = None,
    *,
    tau_min: ArrayLike | None = None,
    tau_max: ArrayLike | None = None,
    x_grav: ArrayLike | None = None,
    fraction: float = 0.5,
) -> VelocityRobustness:
    """Velocity-robust acceleration radius r*(q, v), safe speed and zero speed.

    .. math:: r^*(q, v) = \\max\\Big(0, \\min_i \\big[d_i^0 + v^2
              \\min(0, \\lambda_{min}(\\textstyle\\sum_k n_{ik} H_k))\\big]\\Big)

    where ``n_i . x <= d_i^0`` are the facets of the stationary polytope
    (Eq. (12) with ``x_bias = x_grav``).  The formula is exact: the polytope
    at ``qd`` is the stationary one translated by ``x_vel(qd)``, a ball
    around 0 lies in it iff ``r <= d_i^0 + n_i . x_vel(qd)`` for every i,
    and ``min_{|qd| <= v} qd^T N_i qd = v^2 min(0, lambda_min(N_i))``.  The
    minimum over facets and the minimum over qd commute, so r*(q, v) is the
    minimum over ``|qd| <= v`` of the per-state r*, attained at
    :meth:`VelocityRobustness.worst_qd`.

    Parameters
    ----------
    J : (m, n) array_like
    M : (n, n) array_like
    H : (m, n, n) array_like
        Velocity Hessians at the same q (:func:`velocity_hessians`); scale
        them with :func:`scale_hessians` to measure speed against velocity limits.
    tau_limits : (n,) array_like, optional
        Symmetric torque limits.
    tau_min, tau_max : (n,) array_like, optional
        Asymmetric torque limits, keyword-only pair.
    x_grav : (m,) array_like, optional
        Gravity bias at q (Eq. (7)); zero by default.
    fraction : float, default 0.5
        For the safe speed, in (0, 1].

    Returns
    -------
    VelocityRobustness

    Examples
    --------
    Unit-square polytope, velocity pulling it along -x at rate 1:

    >>> rob = velocity_robustness(np.eye(2), np.eye(2), [[[-1.0, 0], [0, 0]], [[0, 0], [0, 0]]],
    ...                           [1.0, 1.0])
    >>> rob.stationary_radius, rob.radius(0.5), rob.safe_speed, rob.zero_speed
    (1.0, 0.75, 0.7071067811865476, 1.0)
    """
    JMinv = torque_to_acceleration(J, M)
    m, n = JMinv.shape
    H = check_hessians(H)
    if H.shape != (m, n, n):
        raise ValueError(f"H must have shape {(m, n, n)} to match J, got {H.shape}")
    lo, hi = check_torque_limits(n, tau_limits, tau_min=tau_min, tau_max=tau_max)
    fraction = float(fraction)
    if not (0.0 < fraction <= 1.0):
        raise ValueError(f"fraction must lie in (0, 1], got {fraction!r}")
    xg = np.zeros(m) if x_grav is None else check_vector("x_grav", x_grav, m)
    P0 = acceleration_polytope(J, M, tau_min=lo, tau_max=hi, x_bias=xg)
    return _robustness_from_polytope(P0, H, fraction)


def _robustness_from_polytope(P0: AccelerationPolytope, H, fraction: float) -> VelocityRobustness:
    w, V = np.linalg.eigh(_combine(H, P0.normals))
    lam = w[:, 0].copy()
    flat = bool(P0.is_flat)
    r0 = 0.0 if flat else max(0.0, float(P0.offsets.min()))
    return VelocityRobustness(
        normals=P0.normals,
        offsets=P0.offsets,
        facet_eigenvalues=lam,
        facet_qd=V[:, :, 0].copy(),
        stationary_radius=r0,
        fraction=fraction,
        safe_speed=_closed_form_speed(P0.offsets, lam, r0, flat, fraction),
        zero_speed=_closed_form_speed(P0.offsets, lam, r0, flat, 0.0),
        flat=flat,
    )


# ------------------------------------------------------------------- analysis
@dataclass(frozen=True)
class VelocityAnalysis:
    """Everything the velocity-bias map says about a robot at one configuration.

    Attributes
    ----------
    robot : str
        Robot name.
    q : (n,) ndarray
        Configuration.
    x : (m,) ndarray
        End-effector position, m.
    J : (m, n) ndarray
    M : (n, n) ndarray
    x_grav : (m,) ndarray
        Gravity bias, m/s^2.
    qd_scale : (n,) ndarray or None
        Per-joint velocity scale; when given, every speed is the norm of
        ``qd / qd_scale`` and H is in those units.
    H : (m, n, n) ndarray
        Velocity Hessians (scaled if ``qd_scale``).
    map : VelocityMap
        Tight beta and extreme directions.
    polytope : AccelerationPolytope
        The stationary polytope (gravity bias only).
    robustness : VelocityRobustness
        r*(q, v), safe speed, zero speed.
    """

    robot: str
    q: NDArray[np.float64]
    x: NDArray[np.float64]
    J: NDArray[np.float64]
    M: NDArray[np.float64]
    x_grav: NDArray[np.float64]
    qd_scale: NDArray[np.float64] | None
    H: NDArray[np.float64]
    map: VelocityMap
    polytope: AccelerationPolytope
    robustness: VelocityRobustness

    def bias_set(self, speed: float = 1.0, *, num: int = 720) -> VelocityBiasSet:
        """The velocity-bias set at ``speed``; see :func:`velocity_bias_set`."""
        return velocity_bias_set(self.H, speed=speed, num=num)

    def to_dict(self, speed: float = 1.0) -> dict:
        """The JSON form printed by ``dynmanip velocity --json``.

        Keys include ``H`` (m x n x n), ``beta``, ``robust_radius`` (at
        ``speed``), ``stationary_radius``, ``safe_speed`` and ``zero_speed``
        (inf is written as null by the CLI).
        """
        rob, b = self.robustness, self.map.beta
        return {
            "robot": self.robot,
            "q": self.q.tolist(),
            "x": self.x.tolist(),
            "qd_scale": None if self.qd_scale is None else self.qd_scale.tolist(),
            "H": self.H.tolist(),
            "beta": b.beta,
            "beta_upper": b.upper,
            "beta_qd": b.qd.tolist(),
            "beta_direction": b.direction.tolist(),
            "axes": [
                {
                    "direction": d.direction.tolist(),
                    "max": d.max,
                    "qd_max": d.qd_max.tolist(),
                    "min": d.min,
                    "qd_min": d.qd_min.tolist(),
                }
                for d in self.map.axes
            ],
            "x_grav": self.x_grav.tolist(),
            "speed": float(speed),
            "robust_radius": rob.radius(speed),
            "robust_radius_at_speed": rob.radius_at_speed(speed),
            "worst_qd": rob.worst_qd(speed).tolist(),
            "stationary_radius": rob.stationary_radius,
            "fraction": rob.fraction,
            "safe_speed": rob.safe_speed,
            "zero_speed": rob.zero_speed,
            "facets": {
                "normals": rob.normals.tolist(),
                "offsets": rob.offsets.tolist(),
                "eigenvalues": rob.facet_eigenvalues.tolist(),
            },
        }


def _check_qd_scale(qd_scale, n: int):
    if qd_scale is None:
        return None
    s = check_vector("qd_scale", qd_scale, n)
    if np.any(s <= 0):
        raise ValueError(f"qd_scale must be positive, got {s.tolist()}")
    return s


def velocity_analysis(
    robot,
    q: ArrayLike,
    *,
    fraction: float = 0.5,
    qd_scale: ArrayLike | None = None,
    rtol: float = BETA_RTOL,
) -> VelocityAnalysis:
    """The velocity-bias map, tight beta and velocity-robust radius of ``robot`` at ``q``.

    Parameters
    ----------
    robot : Robot
    q : (n,) array_like
    fraction : float, default 0.5
        For the safe speed, in (0, 1].
    qd_scale : (n,) array_like, optional
        Per-joint velocity limits; speeds are then measured as ``|qd / qd_scale|``.
    rtol : float
        Relative gap of the beta certificate.

    Returns
    -------
    VelocityAnalysis

    Examples
    --------
    >>> from dynmanip.robot import chiacchio3
    >>> va = velocity_analysis(chiacchio3(), [np.pi / 2, -np.pi / 2, -np.pi / 2])
    >>> round(va.map.beta.beta, 3), round(va.robustness.safe_speed, 2)
    (1.308, 5.14)
    """
    q = check_vector("q", q, robot.n)
    scale = _check_qd_scale(qd_scale, robot.n)
    J, M = robot.jacobian(q), robot.mass_matrix(q)
    x_grav = gravity_bias(J, M, robot.gravity_torque(q))
    H = velocity_hessians(robot, q)
    if scale is not None:
        H = scale_hessians(H, scale)
    fraction = float(fraction)
    if not (0.0 < fraction <= 1.0):
        raise ValueError(f"fraction must lie in (0, 1], got {fraction!r}")
    P0 = acceleration_polytope(J, M, tau_min=robot.tau_min, tau_max=robot.tau_max, x_bias=x_grav)
    return VelocityAnalysis(
        robot=robot.name,
        q=q,
        x=robot.position(q),
        J=J,
        M=M,
        x_grav=x_grav,
        qd_scale=scale,
        H=H,
        map=velocity_map(H, rtol=rtol),
        polytope=P0,
        robustness=_robustness_from_polytope(P0, H, fraction),
    )


# --------------------------------------------------------- a priori vs a posteriori
@dataclass(frozen=True)
class RobustnessAlongStates:
    """The a priori velocity-robust radius against the actual r* along states.

    Attributes
    ----------
    speed : (T,) ndarray
        ``|qd_t|`` (or ``|qd_t / qd_scale|``).
    actual_radius : (T,) ndarray
        r* of the polytope at the state (q_t, qd_t), computed directly from
        Eq. (12) with ``x_bias = x_vel + x_grav`` (a posteriori).
    robust_radius : (T,) ndarray
        r*(q_t, speed_t): the bound for every ``|qd| <= speed_t`` (a priori).
    robust_radius_at_speed : (T,) ndarray
        The bound for every ``|qd| = speed_t``; ``robust <= at_speed <= actual``.
    stationary_radius : (T,) ndarray
        r*(q_t, 0).
    x_vel_norm : (T,) ndarray
        ``|x_vel(q_t, qd_t)|``.
    safe_speed, zero_speed : (T,) ndarray
        At each q_t (inf where velocity never reduces the radius).
    beta : (T,) ndarray or None
        Tight beta(q_t), when asked for.
    fraction : float
    """

    speed: NDArray[np.float64]
    actual_radius: NDArray[np.float64]
    robust_radius: NDArray[np.float64]
    robust_radius_at_speed: NDArray[np.float64]
    stationary_radius: NDArray[np.float64]
    x_vel_norm: NDArray[np.float64]
    safe_speed: NDArray[np.float64]
    zero_speed: NDArray[np.float64]
    beta: NDArray[np.float64] | None
    fraction: float

    @property
    def margin(self) -> NDArray[np.float64]:
        """``actual_radius - robust_radius`` (never negative, up to round-off), shape (T,)."""
        return self.actual_radius - self.robust_radius

    def violations(self, atol: float = 1e-9) -> int:
        """Number of states where the actual r* falls below the a priori bound by > atol.

        Checked against ``robust_radius_at_speed`` (the bound for ``|qd|`` exactly
        the state's speed), the tighter of the two bounds; ``atol`` is relative
        to the largest stationary radius.
        """
        scale = max(1.0, float(np.max(self.stationary_radius, initial=0.0)))
        return int(np.sum(self.actual_radius < self.robust_radius_at_speed - atol * scale))

    def columns(self) -> dict:
        """Columns for :func:`~dynmanip.report.write_csv`."""
        cols = {
            "speed": self.speed,
            "actual_radius": self.actual_radius,
            "robust_radius": self.robust_radius,
            "robust_radius_at_speed": self.robust_radius_at_speed,
            "stationary_radius": self.stationary_radius,
            "x_vel_norm": self.x_vel_norm,
            "safe_speed": self.safe_speed,
            "zero_speed": self.zero_speed,
        }
        if self.beta is not None:
            cols["beta"] = self.beta
        return cols


def robustness_along(
    robot,
    Q: ArrayLike,
    QD: ArrayLike,
    *,
    fraction: float = 0.5,
    qd_scale: ArrayLike | None = None,
    with_beta: bool = False,
) -> RobustnessAlongStates:
    """A priori meets a posteriori: robust radius at the current speed vs the actual r*.

    For each state (q_t, qd_t) computes the actual acceleration radius of the
    polytope at that state (Eq. (12), the library's direct route) and the
    velocity-robust radius r*(q_t, |qd_t|) from H_k(q_t) (this module).  By
    construction the actual value can never fall below the bound; the result
    lets you check it (:meth:`RobustnessAlongStates.violations`) and plot it.

    Parameters
    ----------
    robot : Robot
    Q, QD : (T, n) array_like
        Joint positions and velocities, one state per row.
    fraction : float, default 0.5
        For the safe speed at each q_t.
    qd_scale : (n,) array_like, optional
        Per-joint velocity scale (speed = ``|qd / qd_scale|``).
    with_beta : bool, default False
        Also compute the tight beta(q_t) (slower: one sphere search per state).

    Returns
    -------
    RobustnessAlongStates
    """
    Q = check_matrix("Q", Q, (None, robot.n))
    QD = check_matrix("QD", QD, (None, robot.n))
    if Q.shape[0] != QD.shape[0]:
        raise ValueError(f"Q and QD must have the same number of rows, got {len(Q)} and {len(QD)}")
    if Q.shape[0] == 0:
        raise ValueError("Q must contain at least one state")
    scale = _check_qd_scale(qd_scale, robot.n)
    fraction = float(fraction)
    if not (0.0 < fraction <= 1.0):
        raise ValueError(f"fraction must lie in (0, 1], got {fraction!r}")
    T = Q.shape[0]
    out = {k: np.zeros(T) for k in ("speed", "actual", "robust", "sphere", "r0", "xv", "vs", "vz")}
    betas = np.zeros(T) if with_beta else None
    cache: tuple | None = None
    for t in range(T):
        q, qd = Q[t], QD[t]
        if cache is None or not np.array_equal(cache[0], q):
            J, M = robot.jacobian(q), robot.mass_matrix(q)
            JMinv = torque_to_acceleration(J, M)
            x_grav = -JMinv @ robot.gravity_torque(q)
            H = velocity_hessians(robot, q)
            if scale is not None:
                H = scale_hessians(H, scale)
            P0 = acceleration_polytope(
                J, M, tau_min=robot.tau_min, tau_max=robot.tau_max, x_bias=x_grav
            )
            rob = _robustness_from_polytope(P0, H, fraction)
            beta = tight_beta(H, rtol=1e-6).beta if with_beta else None
            cache = (q.copy(), J, M, JMinv, x_grav, rob, beta)
        _, J, M, JMinv, x_grav, rob, beta = cache
        x_vel = -JMinv @ robot.coriolis(q, qd) + robot.jdot_qdot(q, qd)
        P = acceleration_polytope(
            J, M, tau_min=robot.tau_min, tau_max=robot.tau_max, x_bias=x_vel + x_grav
        )
        v = float(np.linalg.norm(qd if scale is None else qd / scale))
        out["speed"][t] = v
        out["actual"][t] = acceleration_radius(P)
        out["robust"][t] = rob.radius(v)
        out["sphere"][t] = rob.radius_at_speed(v)
        out["r0"][t] = rob.stationary_radius
        out["xv"][t] = float(np.linalg.norm(x_vel))
        out["vs"][t] = rob.safe_speed
        out["vz"][t] = rob.zero_speed
        if betas is not None:
            betas[t] = beta
    return RobustnessAlongStates(
        speed=out["speed"],
        actual_radius=out["actual"],
        robust_radius=out["robust"],
        robust_radius_at_speed=out["sphere"],
        stationary_radius=out["r0"],
        x_vel_norm=out["xv"],
        safe_speed=out["vs"],
        zero_speed=out["vz"],
        beta=betas,
        fraction=fraction,
    )


# ------------------------------------------------------------------- plotting
VELOCITY_SET_FACE = "#c0392b"
ROBUST_FACE = "0.55"


def _clip_halfplanes(normals, offsets, bound: float) -> NDArray[np.float64]:
    """Vertices (CCW) of ``{x : normals @ x <= offsets}`` in 2-D, clipped to a box."""
    poly = bound * np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    for nrm, off in zip(normals, offsets):
        if len(poly) == 0:
            break
        s = poly @ nrm - off
        new = []
        for k in range(len(poly)):
            a, b = poly[k], poly[(k + 1) % len(poly)]
            sa, sb = s[k], s[(k + 1) % len(poly)]
            if sa <= 0:
                new.append(a)
            if (sa < 0 < sb) or (sb < 0 < sa):
                new.append(a + (b - a) * (sa / (sa - sb)))
        poly = np.array(new).reshape(-1, 2)
    return poly


def robust_polygon(rob: VelocityRobustness, speed: float) -> NDArray[np.float64]:
    """Vertices (CCW) of the 2-D velocity-robust polytope at ``speed``; (0, 2) if empty."""
    if rob.normals.shape[1] != 2:
        raise ValueError("robust_polygon is for m = 2")
    off = rob.robust_offsets(speed)
    bound = 10.0 * max(1.0, float(np.abs(rob.offsets).max()))
    return _clip_halfplanes(rob.normals, off, bound)


def plot_velocity_bias_set(
    bias_set: VelocityBiasSet,
    ax=None,
    *,
    origin: ArrayLike | None = None,
    scale: float = 1.0,
    facecolor: str = VELOCITY_SET_FACE,
    edgecolor: str = VELOCITY_SET_FACE,
    alpha: float = 0.35,
    label: str | None = None,
    zorder: float = 3,
):
    """Draw the velocity-bias set (filled region in 2-D, hull surface in 3-D).

    Parameters
    ----------
    bias_set : VelocityBiasSet
    ax : matplotlib axes, optional
    origin : (m,) array_like, optional
        Where a zero displacement is drawn (e.g. the stationary polytope's
        centre placed on the end-effector).
    scale : float
        Drawing units per m/s^2.

    Returns
    -------
    matplotlib axes
    """
    from matplotlib.patches import Polygon

    from .plotting import new_axes

    m = bias_set.dim
    ax = new_axes(m) if ax is None else ax
    pts = bias_set.boundary * scale
    if origin is not None:
        pts = pts + check_vector("origin", origin, m)
    if m == 2:
        ax.add_patch(
            Polygon(
                pts,
                closed=True,
                facecolor=facecolor,
                edgecolor=edgecolor,
                alpha=alpha,
                label=label,
                zorder=zorder,
                linewidth=1.5,
            )
        )
        ax.update_datalim(pts)
        ax.autoscale_view()
        return ax
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    coll = Poly3DCollection(
        pts[bias_set.faces], facecolor=facecolor, edgecolor="none", alpha=alpha, label=label
    )
    ax.add_collection3d(coll)
    ax.auto_scale_xyz(pts[:, 0], pts[:, 1], pts[:, 2], had_data=True)
    return ax


def plot_velocity_manipulability(
    analysis: VelocityAnalysis,
    speed: float,
    ax=None,
    *,
    origin: ArrayLike | None = None,
    scale: float = 1.0,
    arm_points: ArrayLike | None = None,
    qd: ArrayLike | None = None,
    num: int = 720,
):
    """The "velocity manipulability" picture at one configuration and speed.

    Draws, with zero acceleration at ``origin``: the stationary polytope
    (light grey); the set of places its centre can be moved to by any
    ``|qd| <= speed`` (``x_grav + speed^2 V``, red); for m = 2 also the
    velocity-robust polytope (accelerations available whatever the velocity,
    dark grey), the envelope of all polytopes (dashed) and the robust ball
    of radius r*(q, speed) (dotted circle).  Optionally the arm and the
    actual polytope at one ``qd``.

    Parameters
    ----------
    analysis : VelocityAnalysis
    speed : float
        Joint speed bound v (rad/s, or scaled units).
    ax : matplotlib axes, optional
    origin : (m,) array_like, optional
        Drawing position of zero acceleration (default: the end-effector
        position when ``arm_points`` is given, else the origin).
    scale : float
        Drawing units per m/s^2.
    arm_points : (k, m) array_like, optional
        Arm polyline to draw (``Robot.link_points(q)[:, axes]``).
    qd : (n,) array_like, optional
        Also draw the polytope at this joint velocity (outline) and its centre.
    num : int
        Resolution of the curved boundaries.

    Returns
    -------
    matplotlib axes
    """
    from matplotlib.patches import Circle, Polygon

    from .plotting import new_axes, plot_arm, plot_point, plot_polytope

    m = analysis.polytope.dim
    ax = new_axes(m) if ax is None else ax
    if origin is None:
        origin = analysis.x if arm_points is not None else np.zeros(m)
    o = check_vector("origin", origin, m)
    P0 = analysis.polytope
    plot_polytope(
        P0,
        ax,
        origin=o,
        scale=scale,
        label="polytope at rest",
        zorder=1,
        alpha=1.0 if m == 2 else 0.2,
    )
    S = analysis.bias_set(speed, num=num)
    rob = analysis.robustness
    if m == 2:
        robust = robust_polygon(rob, speed)
        if len(robust) >= 3:
            ax.add_patch(
                Polygon(
                    o + scale * robust,
                    closed=True,
                    facecolor=ROBUST_FACE,
                    edgecolor="0.25",
                    label=f"robust polytope, |qd| <= {speed:.3g}",
                    zorder=2,
                )
            )
        # envelope P0 + speed^2 V: sum of support points, direction by direction
        vert = P0.center + np.sign(S.directions @ P0.generators) @ P0.generators.T
        env = o + scale * (vert + S.boundary)
        ax.plot(*np.vstack([env, env[:1]]).T, "--", color="0.3", lw=1.0, label="envelope")
        r = rob.radius(speed)
        if r > 0:
            ax.add_patch(
                Circle(tuple(o), scale * r, fill=False, ls=":", color="k", lw=1.2, zorder=4)
            )
    plot_velocity_bias_set(
        S,
        ax,
        origin=o + scale * analysis.x_grav,
        scale=scale,
        label=f"centre reachable, |qd| <= {speed:.3g}",
    )
    if qd is not None and m == 2:
        xv = x_vel_from_hessians(analysis.H, check_vector("qd", qd, analysis.H.shape[1]))
        Pq = zonotope(P0.generators, P0.center + xv)
        plot_polytope(
            Pq, ax, origin=o, scale=scale, facecolor="none", edgecolor="tab:blue", zorder=5
        )
        plot_point(o + scale * Pq.center, ax, facecolor="white", edgecolor="tab:blue", size=6)
    if arm_points is not None:  # on top, so the polytopes do not hide it
        plot_arm(np.asarray(arm_points, dtype=float)[:, :m], ax, zorder=4.5)
    plot_point(o, ax, facecolor="k", size=6, zorder=9)
    plot_point(o + scale * analysis.x_grav, ax, facecolor="0.5", edgecolor="k", size=5)
    return ax


def plot_robust_radius(
    robustness: VelocityRobustness,
    ax=None,
    *,
    max_speed: float | None = None,
    num: int = 400,
    label: str = "robust radius r*(q, v)",
    color: str = "k",
):
    """Plot r*(q, v) against v with the safe speed and the zero speed marked.

    Parameters
    ----------
    robustness : VelocityRobustness
    ax : matplotlib axes, optional
    max_speed : float, optional
        Right end of the speed axis (default: 1.25 x the zero speed, or 5 rad/s).
    num : int
        Number of speeds.

    Returns
    -------
    matplotlib axes
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(6, 4))
    rob = robustness
    if max_speed is None:
        vz = rob.zero_speed
        max_speed = 1.25 * vz if math.isfinite(vz) and vz > 0 else 5.0
    v = np.linspace(0.0, float(max_speed), int(num))
    ax.plot(v, rob.radius(v), color=color, lw=2, label=label)
    r0 = rob.stationary_radius
    ax.axhline(r0, color="0.6", lw=1, ls="--", label="stationary radius r*(q, 0)")
    ax.axhline(rob.fraction * r0, color="0.6", lw=0.8, ls=":")
    if math.isfinite(rob.safe_speed) and rob.safe_speed <= max_speed:
        ax.axvline(rob.safe_speed, color="tab:green", lw=1.2)
        ax.plot(
            [rob.safe_speed],
            [rob.fraction * r0],
            "o",
            color="tab:green",
            label=f"safe speed {rob.safe_speed:.3g} (r* = {rob.fraction:g} r*(q, 0))",
        )
    if math.isfinite(rob.zero_speed) and rob.zero_speed <= max_speed:
        ax.plot(
            [rob.zero_speed], [0.0], "s", color="tab:red", label=f"zero speed {rob.zero_speed:.3g}"
        )
    ax.set_xlabel("joint speed bound v = |qd| (rad/s)")
    ax.set_ylabel("acceleration radius (m/s$^2$)")
    ax.set_xlim(0.0, float(max_speed))
    ax.set_ylim(bottom=0.0)
    return ax
