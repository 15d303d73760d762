"""Euclidean distance from points to zonotopes, for a stack.

From outside, the nearest point of a convex polytope lies on a facet, so the
distance is the smallest distance to a facet: a segment in 2-D, a
parallelogram in 3-D for zonotopes in generic position -- closed forms across
the stack.  Other zonotopes (merged generators, coplanar triples, flat ones,
and every zonotope in m >= 4 dimensions) are solved exactly as the
box-constrained least-squares problem ``min |c + G s - p|`` over
``|s|_inf <= 1`` (bounded-variable least squares).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ._batch import ZonotopeBatch
from ._generators import pairs
from ._zonohedron import blocks

__all__ = ["distance_batch"]


def distance_batch(
    z: ZonotopeBatch, points: NDArray[np.float64] | None = None, rows=None
) -> NDArray[np.float64]:
    """Distance from ``points[i]`` (default: the origin) to zonotope i, for ``rows`` (default all).

    Rows where the point lies inside get 0 only up to round-off when they go
    through the closed form (the nearest facet of an inside point is not a
    distance); callers ask for the rows whose point is outside.

    Returns
    -------
    (len(rows),) ndarray
    """
    rows = np.arange(len(z)) if rows is None else np.asarray(rows, dtype=np.intp)
    out = np.empty(rows.size)
    if rows.size == 0:
        return out
    center = z.center[rows] if points is None else z.center[rows] - points[rows]
    closed = z.generic[rows] if z.dim <= 3 else np.zeros(rows.size, dtype=bool)
    if closed.any():
        r = rows[closed]
        out[closed] = _closed_form(z.dim, z.edges[r], z.normals[r], center[closed])
    for j in np.flatnonzero(~closed):
        out[j] = _bvls(z.generators[rows[j]], center[j])
    return out


def _bvls(G: NDArray[np.float64], c: NDArray[np.float64]) -> float:
    """min |c + G s| over |s|_inf <= 1, exactly (bounded-variable least squares)."""
    if G.shape[1] == 0:
        return float(np.linalg.norm(c))
    from scipy.optimize import lsq_linear  # imported here: scipy.optimize is slow to import

    res = lsq_linear(G, -c, bounds=(-1.0, 1.0), method="bvls", tol=1e-12)
    return float(np.linalg.norm(G @ res.x + c))


def _closed_form(m: int, H, normals, c) -> NDArray[np.float64]:
    """Distance from the origin to generic zonotopes ``c + H s`` from outside.

    ``H (R, m, k)`` the generators of the facet construction (``edges``),
    ``normals (R, F, m)`` the facets of the rows (pair order in 3-D).
    """
    if m == 1:  # the segment [c - h, c + h]
        return np.abs(c[:, 0]) - np.abs(H[:, 0, :]).sum(axis=1)
    if m == 2:  # the edge segments of the counter-clockwise walk
        edges = np.concatenate([2 * H, -2 * H], axis=2)  # (R, 2, 2k)
        start = c - H.sum(axis=2)
        verts = start[:, :, None] + (np.cumsum(edges, axis=2) - edges)
        ee = np.sum(edges * edges, axis=1)
        t = np.clip(-np.sum(verts * edges, axis=1) / ee, 0.0, 1.0)
        near = verts + t[:, None, :] * edges
        return np.sqrt(np.sum(near * near, axis=1)).min(axis=1)
    R, _, k = H.shape
    P = k * (k - 1) // 2
    out = np.empty(R)
    # Blocks of rows whose (rows, 2 P, 3) work arrays stay within about BLOCK elements.
    for rows, _ in blocks(R, P, 16):
        out[rows] = _closed_form_3d(H[rows], normals[rows, 0 : 2 * P : 2], c[rows])
    return out


def _closed_form_3d(H, plus, c) -> NDArray[np.float64]:
    """:func:`_closed_form` in 3-D, ``plus (R, P, 3)`` the ``+n`` normal of each pair."""
    # Facet p (pair i < j) with sign +-1 is c +- sum_{l != i,j} sign(n.h_l) h_l
    # + alpha h_i + beta h_j, |alpha|, |beta| <= 1.
    R, _, k = H.shape
    ii, jj = pairs(k)
    P = ii.size
    shift = np.empty((R, P, 3))
    for rows, cols in blocks(R, P, k):  # the signs have one value per (row, pair, generator)
        S = np.sign(plus[rows, cols] @ H[rows])
        own = np.arange(cols.stop - cols.start)
        S[:, own, ii[cols]] = 0.0
        S[:, own, jj[cols]] = 0.0
        shift[rows, cols] = S @ np.swapaxes(H[rows], 1, 2)  # (r, p, 3)
    fc = np.concatenate([c[:, None, :] + shift, c[:, None, :] - shift], axis=1)  # (R, 2P, 3)
    a = np.swapaxes(H[:, :, ii], 1, 2)
    b = np.swapaxes(H[:, :, jj], 1, 2)
    a = np.concatenate([a, a], axis=1)
    b = np.concatenate([b, b], axis=1)
    aa, bb, ab = (np.sum(u * v, axis=2) for u, v in ((a, a), (b, b), (a, b)))
    fa, fb = np.sum(fc * a, axis=2), np.sum(fc * b, axis=2)

    def dist(al, be):
        p = fc + al[..., None] * a + be[..., None] * b
        return np.sqrt(np.sum(p * p, axis=2))

    det = aa * bb - ab * ab  # > 0: h_i, h_j are not parallel in a generic state
    alpha = (-fa * bb + fb * ab) / det
    beta = (-fb * aa + fa * ab) / det
    inside = (np.abs(alpha) <= 1.0) & (np.abs(beta) <= 1.0)
    best = np.where(inside, dist(np.clip(alpha, -1, 1), np.clip(beta, -1, 1)), np.inf)
    for fixed in (-1.0, 1.0):
        be = np.full_like(aa, fixed)
        al = np.clip(-(fa + fixed * ab) / aa, -1.0, 1.0)
        best = np.minimum(best, dist(al, be))
        al = np.full_like(aa, fixed)
        be = np.clip(-(fb + fixed * ab) / bb, -1.0, 1.0)
        best = np.minimum(best, dist(al, be))
    return best.min(axis=1)
