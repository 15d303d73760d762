"""The velocity-bias set {x_vel(qd) : |qd| <= speed}: the "velocity manipulability" shape."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import MAX_POINTS, check_count, check_number, check_vector
from ._hessians import check_hessians, combine, x_vel_from_hessians

__all__ = ["VelocityBiasSet", "velocity_bias_set"]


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
        lam = float(np.linalg.eigvalsh(combine(self.H, d))[-1])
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
    speed = check_number("speed", speed, minimum=0, unit="rad/s")
    if speed > 1e150:  # the set scales with speed**2, which would overflow
        raise ValueError(f"speed is too large for the velocity-bias set, got {speed:g} rad/s")
    if int(num) < 8:
        raise ValueError(f"num must be at least 8, got {num!r}")
    num = check_count("num", num, minimum=8, maximum=MAX_POINTS, why="points of a figure")
    if m == 2:
        t = 2.0 * np.pi * np.arange(num) / num
        U = np.column_stack([np.cos(t), np.sin(t)])
    else:
        U = _sphere_directions(num)
    w, V = np.linalg.eigh(combine(H, U))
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
