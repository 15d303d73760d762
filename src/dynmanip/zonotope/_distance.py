"""Euclidean distance from points to zonotopes, for a stack.

From outside, the nearest point of a convex polytope lies on a facet, so the
distance is the smallest distance to a facet: a segment in 2-D, a
parallelogram in 3-D for zonotopes in generic position -- closed forms across
the stack.  Other zonotopes (merged generators, coplanar triples, flat ones,
and every zonotope in m >= 4 dimensions) are solved exactly as the
box-constrained least-squares problem ``min |c + G s - p|`` over
``|s|_inf <= 1``, by the active-set method of bounded-variable least squares
run across the stack (SciPy's BVLS for a row that does not settle).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ._batch import ZonotopeBatch
from ._generators import column_norms, pairs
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
    other = np.flatnonzero(~closed)
    if other.size:
        out[other] = _box_least_squares(z.generators[rows[other]], center[other])
    return out


def _box_least_squares(G: NDArray[np.float64], c: NDArray[np.float64]) -> NDArray[np.float64]:
    """min |c + G s| over |s|_inf <= 1 for a stack ``G (R, m, k)``, ``c (R, m)``: shape (R,).

    The active-set method of bounded-variable least squares (Stark and Parker),
    run on the whole stack at once: from the corner facing ``-c``, each step
    either solves the least-squares problem of the free coefficients (the
    others at their bounds) and frees the bound coefficient whose gradient
    most violates the optimality conditions, or -- when that solution leaves
    the box -- moves towards it up to the box and binds the coefficients that
    reach it.  A row is done when the optimality (KKT) conditions hold to
    round-off; a row that does not get there in ``3 k + 10`` steps (ties in
    degenerate geometry) is solved by SciPy's BVLS, one at a time.
    """
    R, m, k = G.shape
    out = np.empty(R)
    if k == 0 or R == 0:
        out[:] = np.sqrt(np.add.reduce(c * c, axis=1))
        return out
    s = np.where(np.einsum("rmk,rm->rk", G, c) > 0.0, -1.0, 1.0)
    free = np.zeros((R, k), dtype=bool)
    norms = column_norms(G)  # (R, k)
    scale = np.add.reduce(norms, axis=1) + np.sqrt(np.add.reduce(c * c, axis=1))
    todo = np.arange(R)
    for _ in range(3 * k + 10):
        if todo.size == 0:
            break
        Gt, st, ft = G[todo], s[todo], free[todo]
        # The free coefficients by least squares, the bound ones fixed.
        rhs = c[todo] + np.einsum("rmk,rk->rm", Gt, np.where(ft, 0.0, st))
        zf = -np.einsum("rkm,rm->rk", np.linalg.pinv(Gt * ft[:, None, :]), rhs)
        z = np.where(ft, zf, st)
        inside = np.logical_and.reduce(np.abs(z) <= 1.0, axis=1)
        # Out of the box: move towards z up to the box; bind what reaches it.
        out_rows = np.flatnonzero(~inside)
        if out_rows.size:
            so, zo, fo = st[out_rows], z[out_rows], ft[out_rows]
            with np.errstate(divide="ignore", invalid="ignore"):
                bound = np.where(zo > 0.0, 1.0, -1.0)
                alpha = np.where(fo & (np.abs(zo) > 1.0), (bound - so) / (zo - so), np.inf)
            step = np.clip(np.min(alpha, axis=1), 0.0, 1.0)
            moved = np.clip(so + step[:, None] * (zo - so), -1.0, 1.0)
            hit = fo & (alpha <= step[:, None] * (1.0 + 1e-12) + 1e-15)
            s[todo[out_rows]] = np.where(hit, bound, moved)
            free[todo[out_rows]] = fo & ~hit
        # In the box: the optimality conditions at the bound coefficients.
        in_rows = np.flatnonzero(inside)
        if in_rows.size:
            zi, fi, Gi = z[in_rows], ft[in_rows], Gt[in_rows]
            r = c[todo[in_rows]] + np.einsum("rmk,rk->rm", Gi, zi)
            grad = np.einsum("rmk,rm->rk", Gi, r)  # of |r|^2 / 2
            dist = np.sqrt(np.add.reduce(r * r, axis=1))
            tol = 1e-12 * norms[todo[in_rows]] * dist[:, None]
            # s = +1 needs grad <= 0, s = -1 needs grad >= 0; free ones need grad = 0
            viol = np.where(fi, np.abs(grad) - tol, grad * zi - tol)
            worst = np.argmax(np.where(fi, -np.inf, viol), axis=1)
            rows_i = np.arange(in_rows.size)
            optimal = np.logical_and.reduce(viol <= 0.0, axis=1)
            optimal |= dist <= 1e-12 * scale[todo[in_rows]]  # reached the point: inside
            ok_free = np.logical_and.reduce(~fi | (viol <= 0.0), axis=1)
            s[todo[in_rows]] = zi
            out[todo[in_rows[optimal]]] = dist[optimal]
            go = ~optimal & ok_free & (viol[rows_i, worst] > 0.0) & ~fi[rows_i, worst]
            free[todo[in_rows[go]], worst[go]] = True
            # a free coefficient off its optimum (round-off in the solve): leave it to SciPy
            stuck = ~optimal & ~go
            todo_done = np.zeros(todo.size, dtype=bool)
            todo_done[in_rows[optimal]] = True
            for j in in_rows[stuck]:
                out[todo[j]] = _bvls(G[todo[j]], c[todo[j]])
                todo_done[j] = True
            todo = todo[~todo_done]
    for i in todo:  # did not settle: ties in degenerate geometry
        out[i] = _bvls(G[i], c[i])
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
