"""H_k: the velocity bias of Eq. (6) as exact quadratic forms in the joint velocity."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import check_vector
from ..dynamics import velocity_bias

__all__ = [
    "check_hessians",
    "combine",
    "polarize_quadratic",
    "scale_hessians",
    "velocity_hessians",
    "x_vel_from_hessians",
]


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
        raise ValueError(
            f"{name} must have 1, 2 or 3 task rows m, got {arr.shape[0]}: the velocity-bias map "
            "works on tasks of at most three components (choose them with --axes / axes=)"
        )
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
    values = np.array([np.asarray(func(x), dtype=float).reshape(-1) for x in _probes(n)])
    return _polarized(values, n)


def _probes(n: int) -> NDArray[np.float64]:
    """The unit vectors e_i, then e_i + e_j for i < j: the points of the polarization."""
    ii, jj = np.triu_indices(n, 1)
    eye = np.eye(n)
    return np.vstack([eye, eye[ii] + eye[jj]])


def _polarized(values: NDArray[np.float64], n: int) -> NDArray[np.float64]:
    """H (m, n, n) from the values (n + n(n-1)/2, m) of the quadratic forms at :func:`_probes`."""
    diag, pairs = values[:n], values[n:]
    ii, jj = np.triu_indices(n, 1)
    H = np.zeros((values.shape[1], n, n))
    H[:, np.arange(n), np.arange(n)] = diag.T
    off = 0.5 * (pairs - diag[ii] - diag[jj]).T
    H[:, ii, jj] = off
    H[:, jj, ii] = off
    return H


def velocity_hessians(robot, q: ArrayLike) -> NDArray[np.float64]:
    """The matrices H_k(q) with ``x_vel_k(q, qd) = qd^T H_k(q) qd`` exactly, shape (m, n, n).

    .. math:: \\ddot{x}_{vel} = -J M^{-1} C(q, \\dot q) + \\dot J \\dot q
              = [\\dot q^T H_k(q) \\dot q]_k \\qquad (6)

    Both terms of Eq. (6) are exact quadratic forms in ``qd``:
    ``C_j = qd^T Gamma_j(q) qd`` (Christoffel symbols) and
    ``(J_dot qd)_k = qd^T (d^2 x_k / dq^2) qd``, so
    ``H_k = d^2 x_k/dq^2 - sum_j (J M^-1)_kj Gamma_j`` (symmetrized).  It is
    computed by polarization (:func:`polarize_quadratic`) of the robot's own
    ``x_vel`` at ``n (n + 1) / 2`` joint velocities, evaluated in one batch
    (:func:`dynmanip.dynamics.velocity_bias`), so it agrees with Eq. (6) to
    round-off for every ``qd``.

    Parameters
    ----------
    robot : RobotModel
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
    probes = _probes(robot.n)
    terms = robot.batch_terms(np.broadcast_to(q, probes.shape), probes)
    return _polarized(velocity_bias(terms.J, terms.M, terms.C, terms.jdot_qdot), robot.n)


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


def combine(H: NDArray[np.float64], u: NDArray[np.float64]) -> NDArray[np.float64]:
    """``sum_k u_k H_k`` for u (m,) -> (n, n) or (N, m) -> (N, n, n)."""
    return np.tensordot(u, H, axes=([-1], [0]))
