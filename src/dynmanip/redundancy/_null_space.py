"""The joint velocity that keeps the end-effector still: the null space of J."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._linalg import RANK_RTOL
from .._validation import check_matrix, check_number

__all__ = ["DRIVE_TOL", "check_index", "check_speed", "null_space", "self_motion_velocity"]

DRIVE_TOL = 1e-9
"""Below this norm of the null-space component along the drive joint (the null
space basis is orthonormal, so the norm is at most 1) the joint cannot drive the
self-motion."""


def check_index(name: str, value, n: int) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be an integer joint index, got {value!r}")
    if not 0 <= int(value) < n:
        raise ValueError(f"{name} must be a joint index in 0..{n - 1}, got {value}")
    return int(value)


def check_speed(speed) -> float:
    return check_number("speed", speed, unit="rad/s")


def null_space(J: NDArray[np.float64], where: str = "") -> NDArray[np.float64]:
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
    drive = check_index("drive", drive, n)
    speed = check_speed(speed)
    N = null_space(J)
    w = N[drive]
    norm = float(np.linalg.norm(w))
    if norm <= DRIVE_TOL:
        raise ValueError(
            f"joint {drive + 1} (index {drive}) cannot drive the self-motion here: the null "
            f"space of J has no component along it (|N_k| = {norm:.1e}); the self-motion "
            "turns back in this joint, choose another drive joint or configuration"
        )
    return speed * (N @ w) / norm**2
