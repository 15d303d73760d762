"""Manipulability ellipsoids: Chiacchio's weighted dynamic ellipsoid and the kinematic one.

The weighted dynamic manipulability ellipsoid (Eqs. (13)-(17)) is the image
of the unit torque sphere ``|tau_tilde| <= 1`` under Eq. (12).  With the
weight ``Q = M L^-2 M`` and the weighted pseudoinverse
``J_Q^+ = Q^-1 J^T (J Q^-1 J^T)^-1`` (Eq. (16)) its shape matrix is
``N = J_Q^+T Q J_Q^+`` (Eq. (17)).  Writing ``A = J M^-1 L`` one finds
``J Q^-1 J^T = A A^T`` and hence ``N = (A A^T)^-1``: the principal axes are
the left singular vectors of ``A`` and the radii its singular values.  We
compute the ellipsoid from that SVD, which stays defined when ``A`` is rank
deficient (a zero radius, where ``N`` would not exist), and keep
:func:`weighted_shape_matrix` as the literal Eq. (17) for checking.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _linalg
from ._validation import check_matrix, check_square, check_torque_limits, check_vector
from .capability import checked_polytope_generators
from .dynamics import single_torque_to_acceleration

__all__ = [
    "Ellipsoid",
    "ellipsoid_from_map",
    "principal_axes",
    "dynamic_manipulability_ellipsoid",
    "kinematic_ellipsoid",
    "weighted_pseudoinverse",
    "weighted_shape_matrix",
]


@dataclass(frozen=True)
class Ellipsoid:
    """The ellipsoid ``{center + A u : |u| <= 1}`` in principal-axis form.

    Attributes
    ----------
    center : (m,) ndarray
    axes : (m, m) ndarray
        One unit principal axis per row, in the order of ``radii``.
    radii : (m,) ndarray
        Semi-axis lengths, non-increasing; zero along directions the map does
        not reach (a flat ellipsoid).
    """

    center: NDArray[np.float64]
    axes: NDArray[np.float64]
    radii: NDArray[np.float64]

    @property
    def dim(self) -> int:
        return int(self.center.shape[0])

    def boundary(self, num: int = 100) -> NDArray[np.float64]:
        """Points on the boundary of a 2-D ellipsoid, shape (num, 2)."""
        if self.dim != 2:
            raise ValueError("boundary() draws 2-D ellipses only; use surface() in 3-D")
        t = np.linspace(0.0, 2.0 * np.pi, num)
        circle = np.column_stack([np.cos(t), np.sin(t)])
        return self.center + (circle * self.radii) @ self.axes

    def surface(self, num: int = 30) -> tuple[NDArray, NDArray, NDArray]:
        """Mesh of a 3-D ellipsoid surface: X, Y, Z arrays of shape (num, num)."""
        if self.dim != 3:
            raise ValueError("surface() is for 3-D ellipsoids; use boundary() in 2-D")
        u, v = np.meshgrid(np.linspace(0, 2 * np.pi, num), np.linspace(0, np.pi, num))
        sphere = np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)], axis=-1)
        pts = self.center + (sphere * self.radii) @ self.axes
        return pts[..., 0], pts[..., 1], pts[..., 2]

    def contains(self, x: ArrayLike, *, atol: float = 1e-9) -> bool:
        """Whether ``x`` lies in the ellipsoid (flat directions need equality)."""
        x = check_vector("x", x, self.dim)
        coords = self.axes @ (x - self.center)
        scale = max(1.0, float(self.radii.max(initial=0.0)))
        flat = self.radii <= atol * scale
        if np.any(np.abs(coords[flat]) > atol * scale):
            return False
        return bool(np.sum((coords[~flat] / self.radii[~flat]) ** 2) <= 1.0 + atol)


def principal_axes(U: NDArray[np.float64], s: NDArray[np.float64]):
    """Axes and radii of ellipsoids from the SVDs of their maps, for a stack.

    The one statement of the sign convention: each unit axis has its
    largest-magnitude component positive.

    Parameters
    ----------
    U : (N, m, m) ndarray
        Left singular vectors (columns), as from ``np.linalg.svd`` of an
        ``(N, m, n)`` stack.
    s : (N, p) ndarray
        Singular values, non-increasing, ``p = min(m, n)``.

    Returns
    -------
    axes : (N, m, m) ndarray
        One unit principal axis per row.
    radii : (N, m) ndarray
        Semi-axes, zero-padded when p < m.
    """
    N, m = U.shape[0], U.shape[1]
    lead = abs(U).argmax(axis=1)  # (N, m): the largest component of each axis (column of U)
    sign = np.sign(U.reshape(N, m * m).take(lead * m + _columns(N, m)))
    axes = (U * sign[:, None, :]).swapaxes(1, 2)
    if s.shape[1] == m:
        return axes, s
    radii = np.zeros((N, m))
    radii[:, : s.shape[1]] = s
    return axes, radii


@functools.lru_cache(maxsize=16)
def _columns(N: int, m: int) -> NDArray[np.intp]:
    """Flat index of row 0, column c of state i in an (N, m, m) stack (read-only)."""
    index = (np.arange(N) * (m * m))[:, None] + np.arange(m)[None, :]
    index.setflags(write=False)
    return index


def ellipsoid_from_map(A: ArrayLike, center: ArrayLike | None = None) -> Ellipsoid:
    """The image of the unit ball under ``u -> center + A u``.

    Parameters
    ----------
    A : (m, n) array_like
    center : (m,) array_like, optional

    Returns
    -------
    Ellipsoid
        Radii are the singular values of ``A`` (padded with zeros when
        n < m), axes the corresponding left singular vectors.
    """
    A = check_matrix("A", A)
    m = A.shape[0]
    c = np.zeros(m) if center is None else check_vector("center", center, m)
    U, s = _linalg.left_singular(A[None])
    axes, radii = principal_axes(U, s)
    return Ellipsoid(center=c, axes=axes[0], radii=radii[0])


def dynamic_manipulability_ellipsoid(
    J: ArrayLike,
    M: ArrayLike,
    tau_limits: ArrayLike | None = None,
    *,
    tau_min: ArrayLike | None = None,
    tau_max: ArrayLike | None = None,
    x_bias: ArrayLike | None = None,
) -> Ellipsoid:
    """Chiacchio's weighted dynamic manipulability ellipsoid, Eqs. (13)-(17).

    .. math:: (\\ddot x - \\ddot x_{bias})^T N (\\ddot x - \\ddot x_{bias}) \\le 1,
              \\quad N = J_Q^{\\dagger T} Q J_Q^\\dagger = (J M^{-1} L)^{-T}(J M^{-1} L)^{-1}

    Parameters
    ----------
    J : (m, n) array_like
    M : (n, n) array_like
    tau_limits : (n,) array_like, optional
        Symmetric torque limits (the diagonal of L).
    tau_min, tau_max : (n,) array_like, optional
        Asymmetric limits; L is then the half-range and the centre moves by
        ``J M^-1 (tau_min + tau_max) / 2``.
    x_bias : (m,) array_like, optional
        Acceleration bias (Eq. (12)); zero by default.  Pass ``x_grav`` for
        the gravity-only ellipsoid.

    Returns
    -------
    Ellipsoid

    Examples
    --------
    >>> e = dynamic_manipulability_ellipsoid([[1.0, 0.0], [0.0, 1.0]], [[2.0, 0.0], [0.0, 1.0]],
    ...                                      [4.0, 1.0])
    >>> e.radii.tolist()
    [2.0, 1.0]
    """
    JMinv = single_torque_to_acceleration(J, M, "ellipsoid")
    m, n = JMinv.shape
    lo, hi = check_torque_limits(n, tau_limits, tau_min=tau_min, tau_max=tau_max)
    bias = np.zeros(m) if x_bias is None else check_vector("x_bias", x_bias, m)
    return ellipsoid_from_map(*checked_polytope_generators(JMinv, lo, hi, bias))


def kinematic_ellipsoid(J: ArrayLike) -> Ellipsoid:
    """The kinematic manipulability ellipsoid ``{J qd : |qd| <= 1}`` (shape ``J^-T J^-1``).

    Parameters
    ----------
    J : (m, n) array_like

    Returns
    -------
    Ellipsoid
        Centred at the origin; radii are the singular values of J.
    """
    J = check_matrix("J", J)
    return ellipsoid_from_map(J)


def weighted_pseudoinverse(J: ArrayLike, Q: ArrayLike) -> NDArray[np.float64]:
    """Weighted pseudoinverse ``J_Q^+ = Q^-1 J^T (J Q^-1 J^T)^-1``, Eq. (16), shape (n, m).

    Parameters
    ----------
    J : (m, n) array_like
        Of full row rank.
    Q : (n, n) array_like
        Symmetric positive definite weight.

    Returns
    -------
    (n, m) ndarray
    """
    Q = check_square("Q", Q)
    J = check_matrix("J", J, (None, Q.shape[0]))
    QinvJt = np.linalg.solve(Q, J.T)
    return QinvJt @ np.linalg.inv(J @ QinvJt)


def weighted_shape_matrix(J: ArrayLike, M: ArrayLike, tau_limits: ArrayLike) -> NDArray[np.float64]:
    """The shape matrix ``N = J_Q^+T Q J_Q^+`` with ``Q = M L^-2 M``, Eq. (17), shape (m, m).

    The literal formula of the paper, kept as a cross-check of the SVD route
    in :func:`dynamic_manipulability_ellipsoid`; it fails at singular J.

    Parameters
    ----------
    J : (m, n) array_like
    M : (n, n) array_like
    tau_limits : (n,) array_like
        Symmetric torque limits (the diagonal of L).

    Returns
    -------
    (m, m) ndarray
    """
    M = check_square("M", M)
    lim = check_vector("tau_limits", tau_limits, M.shape[0])
    if np.any(lim <= 0):
        raise ValueError(f"tau_limits must be positive, got {lim.tolist()}")
    Q = M @ np.diag(lim**-2.0) @ M
    JQ = weighted_pseudoinverse(J, Q)
    return JQ.T @ Q @ JQ
