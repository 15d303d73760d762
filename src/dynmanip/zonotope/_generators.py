"""Generators: norms, canonical orientation, and merging of zero and parallel ones.

The facet constructions of :mod:`._polygon`, :mod:`._zonohedron` and
:mod:`._hyperplanes` take *reduced* generators: no zero column and no two
parallel ones.  Almost every state of a real arm already is reduced (its
generators are in *generic position*); the others are reduced here, one
state at a time, by dropping the zero generators and summing the parallel
ones -- which does not change the zonotope of exactly parallel generators,
because the coefficients range over a symmetric box.

Parallel means ``|u x v| < ANGLE_TOL`` for the unit generators u, v: a test of
the angle that does not depend on their orientation.  Zero means no longer
than ``RANK_RTOL`` times the longest generator.  What that costs, at most:

* merging two generators at an angle below ``ANGLE_TOL`` shrinks the zonotope
  (the merged one lies inside) and lowers its support function by less than
  ``2 ANGLE_TOL`` times the shorter one's length;
* dropping a zero generator lowers it by that generator's length.

The offsets of a zonotope built from merged or dropped generators are then
recomputed from the generators as given (:mod:`._batch`), so its facets still
contain it; its vertices are corners of the merged generators' box image, so
they lie in it.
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
    "merge_parallel",
    "own_tables",
    "pairwise_sines",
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


def own_tables(k: int, members: NDArray[np.intp]) -> tuple[NDArray[np.bool_], NDArray[np.float64]]:
    """Which of ``k`` generators belong to each subset ``members (p, r)`` (indices).

    Returns ``own (p, k)`` bool and ``own_inf (p, k)``: inf on a subset's own
    generators, 0 elsewhere (added to a projection, it keeps them out of a
    "lies in this plane" test).
    """
    p = members.shape[0]
    own = np.zeros((p, k), dtype=bool)
    own[np.arange(p)[:, None], members] = True
    return own, np.where(own, np.inf, 0.0)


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


def pairwise_sines(units: NDArray[np.float64]) -> NDArray[np.float64]:
    """``|u_i x u_j|`` of the unit generators ``units (m, k)``, shape (k, k).

    The arithmetic of the cross product is that of the facet constructions
    (``a_y b_z - a_z b_y``, ... with ``a = u_i``, ``b = u_j``), so a pair found
    parallel here is the pair they would flag.  For m >= 4 it is the norm of
    the wedge product ``u_i ^ u_j``: of all 2x2 minors ``a_p b_q - a_q b_p``
    (Lagrange's identity; the cross product's components in 3-D), the sine of
    the angle without the cancellation of ``sqrt(1 - (u_i . u_j)^2)``.
    """
    a, b = units[:, :, None], units[:, None, :]
    m = units.shape[0]
    if m == 2:
        return np.abs(a[0] * b[1] - a[1] * b[0])
    if m == 3:
        c0 = a[1] * b[2] - a[2] * b[1]
        c1 = a[2] * b[0] - a[0] * b[2]
        c2 = a[0] * b[1] - a[1] * b[0]
        return np.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
    total = np.zeros((units.shape[1], units.shape[1]))
    for p in range(m):
        for q in range(p + 1, m):
            c = a[p] * b[q] - a[q] * b[p]
            total += c * c
    return np.sqrt(total)


def merge_parallel(
    G: NDArray[np.float64], tol: float
) -> tuple[NDArray[np.float64], NDArray[np.intp], NDArray[np.float64]]:
    """Drop the zero generators of ``G (m, k)`` and sum the parallel ones, with the grouping.

    Generators are grouped greedily in column order: each joins the first
    group whose first member it is parallel to (``|u x v| < ANGLE_TOL``), with
    the sign that points it the same way.  The sums are grouped again until
    no two of them are parallel -- a sum's direction lies between its
    members', so one pass can leave two sums parallel -- which makes the
    result *reduced*: no zero column and no two parallel ones, by the same
    test the facet constructions use.  The zonotope does not grow: the sum
    of two segments contains the segment of their sum, and the support
    function drops by at most ``2 |g| sin(angle)`` per merged generator ``g``
    (so by less than about ``4 ANGLE_TOL`` times the summed lengths of the
    merged generators).

    Parameters
    ----------
    G : (m, k) ndarray
        Generators, m >= 2 (any k >= 0).
    tol : float
        Absolute tolerance: a generator no longer than this counts as zero.

    Returns
    -------
    H : (m, p) ndarray
        The reduced generators, canonically oriented (first clearly non-zero
        component positive), in order of first appearance.
    group : (k,) int ndarray
        Column of ``H`` that each generator went into, -1 for a dropped one.
    orient : (k,) ndarray
        +-1 (0 for a dropped one): ``H[:, g] = sum over group[l] == g of
        orient[l] G[:, l]``.
    """
    m, k = G.shape
    norms = column_norms(G)
    group = np.full(k, -1, dtype=np.intp)
    orient = np.zeros(k)
    keep = np.flatnonzero(norms > tol)
    group[keep] = np.arange(keep.size)
    orient[keep] = 1.0
    H = G[:, keep]
    while H.shape[1] > 1:
        units = H / column_norms(H)
        parallel = pairwise_sines(units) < ANGLE_TOL
        if not np.logical_or.reduce(np.triu(parallel, 1), axis=None):
            break
        p = H.shape[1]
        head = np.arange(p)
        heads = np.zeros(p, dtype=bool)
        for j in range(p):
            earlier = np.flatnonzero(parallel[:j, j] & heads[:j])
            if earlier.size:
                head[j] = earlier[0]
            else:
                heads[j] = True
        sign = np.copysign(1.0, np.add.reduce(units * units[:, head], axis=0))
        new_index = np.cumsum(heads) - 1  # heads in order of first appearance
        target = new_index[head]
        merged = np.zeros((m, int(heads.sum())))
        np.add.at(merged.T, target, (H * sign).T)
        live = group >= 0
        orient[live] *= sign[group[live]]
        group[live] = target[group[live]]
        H = merged
    if H.shape[1]:
        flip = canonical_signs(H / column_norms(H))[0]
        H = H * flip
        live = group >= 0
        orient[live] *= flip[group[live]]
    return H, group, orient


def reduce_generators(G: NDArray[np.float64], tol: float) -> NDArray[np.float64]:
    """Drop the zero generators of ``G (m, k)`` and sum the parallel ones: ``(m, p)``.

    The reduced generators of :func:`merge_parallel`: no zero column and no
    two parallel ones, canonically oriented, in order of first appearance.
    """
    return merge_parallel(G, tol)[0]
