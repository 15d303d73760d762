"""Small dense linear algebra without numpy.linalg's per-call wrapper cost.

The functions of :mod:`numpy.linalg` wrap LAPACK gufuncs
(``numpy.linalg._umath_linalg``) in Python -- type resolution, shape checks,
an ``errstate`` context -- which costs several microseconds per call: more
than the LAPACK work itself for the 7x7 mass matrix and 3x7 maps of one robot
state.  The helpers below call the same gufuncs directly, so their results are
bit-identical to ``np.linalg.cholesky``, ``np.linalg.solve`` and
``np.linalg.svd``; where a numpy release does not provide a gufunc under the
expected name they use the public function instead.

Inputs must be validated float64 arrays (finite, right shapes): the callers
check them at the public boundary.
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

__all__ = ["cholesky_diagonal", "solve", "svd"]


def cholesky_diagonal(M: NDArray[np.float64]) -> list[float] | None:
    """Diagonal of the lower Cholesky factor of the symmetric ``M``, or None if that fails.

    The factorization fails when ``M`` is not positive definite (numerically).
    """
    if _CHOLESKY is None:  # pragma: no cover
        try:
            return np.linalg.cholesky(M).diagonal().tolist()
        except np.linalg.LinAlgError:
            return None
    with np.errstate(invalid="ignore"):  # the gufunc reports failure as NaN + "invalid"
        diag = _CHOLESKY(M).diagonal().tolist()
    return None if diag and diag[0] != diag[0] else diag  # failure fills it with NaN


def solve(A: NDArray[np.float64], B: NDArray[np.float64]) -> NDArray[np.float64]:
    """``np.linalg.solve(A, B)`` for a non-singular square ``A`` and a matrix ``B``."""
    if _SOLVE is None:  # pragma: no cover
        return np.linalg.solve(A, B)
    return _SOLVE(A, B)


def svd(A: NDArray[np.float64]):
    """``np.linalg.svd(A)`` (full matrices): ``U (m, m), s (min(m, n),), Vt (n, n)``.

    Works on a stack ``(..., m, n)`` as well.  When ``m <= n`` the reduced
    factorization is used -- its ``U`` and ``s`` are the full one's (only
    ``Vt`` is cut to ``(m, n)``), and the callers need no more.
    """
    m, n = A.shape[-2:]
    gufunc = _SVD_REDUCED if m <= n else _SVD_FULL
    if gufunc is None:  # pragma: no cover
        return np.linalg.svd(A, full_matrices=m > n)
    with np.errstate(invalid="ignore"):  # non-convergence is reported as NaN + "invalid"
        U, s, Vt = gufunc(A)
    total = float(s.sum())  # NaN where LAPACK did not converge (the input is finite)
    if total != total:  # pragma: no cover
        return np.linalg.svd(A)  # raises LinAlgError, as np.linalg.svd does
    return U, s, Vt
