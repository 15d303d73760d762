"""Small dense linear algebra on stacks, without numpy.linalg's per-call wrapper cost.

The functions of :mod:`numpy.linalg` wrap LAPACK gufuncs
(``numpy.linalg._umath_linalg``) in Python -- type resolution, shape checks,
an ``errstate`` context -- which costs several microseconds per call: more
than the LAPACK work itself for the 7x7 mass matrix and 3x7 maps of one robot
state.  The helpers below call the same gufuncs directly, so their results are
bit-identical to ``np.linalg.cholesky``, ``np.linalg.solve`` and
``np.linalg.svd``; where a numpy release does not provide a gufunc under the
expected name they use the public function instead.  Every helper takes a
stack ``(..., a, b)``: one state is a stack of one.

Inputs must be validated float64 arrays (finite, right shapes): the callers
check them at the public boundary.

This module is also the one home of the numerical-rank tolerance,
:data:`RANK_RTOL`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

try:  # numpy >= 2.0 names; older releases fall back to numpy.linalg below
    from numpy.linalg import _umath_linalg as _gu

    _CHOLESKY = _gu.cholesky_lo
    _SOLVE = _gu.solve
    _SVD_FULL = _gu.svd_f
    _SVD_REDUCED = _gu.svd_s
except (ImportError, AttributeError):  # pragma: no cover - depends on the numpy release
    _CHOLESKY = _SOLVE = _SVD_FULL = _SVD_REDUCED = None

__all__ = ["RANK_RTOL", "cholesky_diagonal", "left_singular", "numerical_rank", "solve", "svd"]

RANK_RTOL = 1e-9
"""Relative tolerance below which a singular value counts as zero: a matrix whose
singular values are ``s_1 >= ... >= s_p`` has numerical rank
``#{s_i > RANK_RTOL * s_1}``."""


def cholesky_diagonal(M: NDArray[np.float64]) -> NDArray[np.float64]:
    """Diagonals of the lower Cholesky factors of a stack of symmetric matrices.

    Parameters
    ----------
    M : (..., n, n) ndarray

    Returns
    -------
    (..., n) ndarray
        NaN rows where the factorization fails (``M`` not positive definite
        numerically).
    """
    if _CHOLESKY is None:  # pragma: no cover
        out = np.full(M.shape[:-1], np.nan)
        flat_in, flat_out = M.reshape(-1, *M.shape[-2:]), out.reshape(-1, M.shape[-1])
        for i, Mi in enumerate(flat_in):
            try:
                flat_out[i] = np.linalg.cholesky(Mi).diagonal()
            except np.linalg.LinAlgError:
                pass
        return out
    with np.errstate(invalid="ignore"):  # the gufunc reports failure as NaN + "invalid"
        return _CHOLESKY(M).diagonal(axis1=-2, axis2=-1)


def solve(A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.float64]:
    """``np.linalg.solve(A, B)`` for non-singular square ``A (..., n, n)`` and ``B (..., n, k)``."""
    if _SOLVE is None:  # pragma: no cover
        return np.linalg.solve(A, B)
    return _SOLVE(A, B)


def svd(A: NDArray[np.float64]):
    """``np.linalg.svd(A)`` of a stack ``(..., m, n)``: ``U (..., m, m), s (..., p), Vt``.

    ``p = min(m, n)``.  When ``m <= n`` the reduced factorization is used -- its
    ``U`` and ``s`` are the full one's (only ``Vt`` is cut to ``(..., m, n)``),
    and the callers need no more.
    """
    m, n = A.shape[-2:]
    gufunc = _SVD_REDUCED if m <= n else _SVD_FULL
    if gufunc is None:  # pragma: no cover
        return np.linalg.svd(A, full_matrices=m > n)
    U, s, Vt = gufunc(A)
    total = np.add.reduce(s, axis=None)
    if total != total:  # pragma: no cover - LAPACK did not converge (the input is finite)
        return np.linalg.svd(A, full_matrices=m > n)  # raises LinAlgError as numpy does
    return U, s, Vt


def left_singular(A: NDArray[np.float64]):
    """Left singular vectors and singular values of a stack ``A (..., m, n)``: ``U, s``.

    ``U (..., m, m)``, ``s (..., p)`` with ``p = min(m, n)``: those of :func:`svd`
    to round-off, each column of ``U`` up to its sign.  For a wide ``A``
    (``m < n``: the ``3 x 7`` maps of an arm) it factors the transpose, a view
    already in LAPACK's column order (``A^T = W S V^T`` gives ``U = V``), in
    about half the time of factoring ``A``.  Rows of numerical rank below m
    (:data:`RANK_RTOL`), whose ``U`` spans a flat zonotope's hull, are
    factored as :func:`svd` does, so that hull keeps its basis.
    """
    m, n = A.shape[-2:]
    if m >= n or _SVD_REDUCED is None or A.size == 0:
        return svd(A)[:2]
    _, s, Vt = _SVD_REDUCED(A.swapaxes(-1, -2))
    full = s[..., m - 1] > RANK_RTOL * s[..., 0]  # False for NaN: LAPACK did not converge
    U = Vt.swapaxes(-1, -2)
    if np.logical_and.reduce(full, axis=None):
        return U, s
    thin = ~full  # and svd raises LinAlgError for a row that does not converge
    U, s = U.copy(), s.copy()
    U[thin], s[thin] = svd(A[thin])[:2]
    return U, s


def numerical_rank(s: NDArray[np.float64]) -> NDArray[np.int64]:
    """Numerical rank from singular values ``s (..., p)`` (non-increasing), shape ``(...)``.

    ``#{s_i > RANK_RTOL * s_1}``; 0 for an all-zero matrix.
    """
    if s.shape[-1] == 0:
        return np.zeros(s.shape[:-1], dtype=np.int64)
    return np.add.reduce(s > RANK_RTOL * s[..., :1], axis=-1)
