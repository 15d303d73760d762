"""The extremes of the velocity-bias map: displacement along a direction, the tight beta
of Eq. (19) with a certificate, and the summary :class:`VelocityMap`."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import check_direction
from ._hessians import check_hessians, combine, x_vel_from_hessians

__all__ = [
    "BETA_RTOL",
    "DirectionalDisplacement",
    "TightBeta",
    "VelocityMap",
    "directional_displacement",
    "tight_beta",
    "velocity_map",
]

BETA_RTOL = 1e-7
"""Default relative gap between the certified upper bound on beta and the attained value."""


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
    w, V = np.linalg.eigh(combine(H, d))
    return DirectionalDisplacement(d, float(w[-1]), V[:, -1].copy(), float(w[0]), V[:, 0].copy())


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
        _, V = np.linalg.eigh(combine(H, u))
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
        w, V = np.linalg.eigh(combine(H, p))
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
