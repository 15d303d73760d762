"""Generators: norms, canonical orientation, and merging of zero and parallel ones.

The facet constructions of :mod:`._polygon` and :mod:`._zonohedron` take
*reduced* generators: no zero column and no two parallel ones.  Almost every
state of a real arm already is reduced (its generators are in *generic
position*); the others are reduced here, one state at a time, by dropping the
zero generators and summing the parallel ones -- which does not change the
zonotope, because the coefficients range over a symmetric box.

Parallel means ``|u x v| < ANGLE_TOL`` for the unit generators u, v: a test of
the angle that does not depend on their orientation.
"""

from __future__ import annotations

import functools

import numpy as np
from numpy.typing import NDArray

from .._linalg import RANK_RTOL

__all__ = [
    "ANGLE_TOL",
    "column_norms",
    "pairs",
    "canonical_signs",
    "reduce_generators",
]

ANGLE_TOL = 1e-9
"""Angle in radians below which two generators count as parallel (or a generator
as lying in a facet plane).  Merging them moves vertices by at most about
``ANGLE_TOL`` times the generator length."""


def column_norms(G: NDArray[np.float64]) -> NDArray[np.float64]:
    """Norms of the generators ``G (..., m, k)``, shape ``(..., k)``."""
    return np.sqrt(np.add.reduce(G * G, axis=-2))


@functools.lru_cache(maxsize=64)
def pairs(k: int) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """The pairs ``i < j`` of ``k`` generators in ``numpy.triu_indices`` order (read-only)."""
    ii, jj = np.triu_indices(k, 1)
    ii.setflags(write=False)
    jj.setflags(write=False)
    return ii, jj


def canonical_signs(units: NDArray[np.float64]) -> NDArray[np.float64]:
    """+-1 per generator so that its first clearly non-zero component is positive.

    ``units (..., m, k)`` -> ``(..., 1, k)``; "clearly" is ``|u| > RANK_RTOL``.
    """
    # With the clearly non-zero components w (|w| in (RANK_RTOL, 1]) weighted by
    # 1e10^(m - 1 - row), the first one outweighs all later ones, so the sign of the
    # weighted sum is its sign (and +1 when there is none).
    weights = _lead_weights(units.shape[-2])
    key = np.add.reduce(units * ((abs(units) > RANK_RTOL) * weights), axis=-2, keepdims=True)
    return np.copysign(1.0, key)


@functools.lru_cache(maxsize=8)
def _lead_weights(m: int) -> NDArray[np.float64]:
    """(m, 1) weights 1e10^(m - 1 - row) of :func:`canonical_signs` (read-only)."""
    weights = (1e10 ** np.arange(m - 1, -1, -1.0))[:, None]
    weights.setflags(write=False)
    return weights


def _sines(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """|a x b| for unit vectors along axis -2 (m = 2 or 3)."""
    if a.shape[-2] == 2:
        return np.abs(a[..., 0, :] * b[..., 1, :] - a[..., 1, :] * b[..., 0, :])
    c0 = a[..., 1, :] * b[..., 2, :] - a[..., 2, :] * b[..., 1, :]
    c1 = a[..., 2, :] * b[..., 0, :] - a[..., 0, :] * b[..., 2, :]
    c2 = a[..., 0, :] * b[..., 1, :] - a[..., 1, :] * b[..., 0, :]
    return np.sqrt(c0 * c0 + c1 * c1 + c2 * c2)


def reduce_generators(G: NDArray[np.float64], tol: float) -> NDArray[np.float64]:
    """Drop the zero generators of ``G (m, k)`` and sum the parallel ones: ``(m, p)``.

    Generators are grouped greedily in column order: each joins the first
    group whose first member it is parallel to, with the sign that points it
    the same way.  Each group's sum keeps its first member's canonical
    orientation (first clearly non-zero component positive), so the result
    is canonically oriented and in order of first appearance.
    """
    norms = column_norms(G)
    keep = norms > tol
    G, norms = G[:, keep], norms[keep]
    k = G.shape[1]
    if k == 0:
        return G.copy()
    units = G / norms
    signs = canonical_signs(units)[0]
    G, units = G * signs, units * signs
    sums: list[NDArray[np.float64]] = []
    heads: list[NDArray[np.float64]] = []
    for j in range(k):
        u = units[:, j]
        for g, head in enumerate(heads):
            if _sines(head[:, None], u[:, None])[0] < ANGLE_TOL:
                sums[g] = sums[g] + np.copysign(1.0, head @ u) * G[:, j]
                break
        else:
            sums.append(G[:, j].copy())
            heads.append(u)
    return np.array(sums).T
