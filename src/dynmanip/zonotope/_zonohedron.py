"""3-D zonotopes (zonohedra): facets, vertices and facet polygons, for a stack.

Every pair of reduced generators (none zero, no two parallel) spans a plane
with unit normal ``n = u_i x u_j``; each plane contributes the two facets
``+-n`` with offset ``sum_l |n . h_l|`` over the generators off the plane.
In generic position no third generator lies in a plane, the k generators give
``k (k - 1)`` facets in pair order, and each facet is the parallelogram
``sum_{l off} sign(n . h_l) h_l +- h_i +- h_j``.  Where three or more
generators are coplanar (to ``ANGLE_TOL``), the pairs of one plane are
grouped: the first pair in order stands for the plane, and its facet is the
2-D zonotope of all the plane's generators.

Vertices are named by their sign vectors: a vertex of a zonotope is
``sum_l s_l h_l`` for one sign vector s, and the corner of every facet through
it has the same s.  So the corners of all facets are merged into vertices
exactly, by their sign vectors, with no distance tolerance.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from ._generators import ANGLE_TOL, pairs
from ._polygon import zonogon, zonogon_signs

__all__ = ["Zonohedron", "zonohedron", "zonohedron_polygons"]

_sum, _any, _min = np.add.reduce, np.logical_or.reduce, np.minimum.reduce  # without wrappers
_BOTH = np.ones((1, 1, 2))


class Zonohedron(NamedTuple):
    """Facets of a stack of zonohedra centred at the origin.

    Attributes
    ----------
    normals : (N, F, 3) ndarray
        Unit outward normals, F = k (k - 1): per generator pair (i < j, in
        ``numpy.triu_indices`` order) the facet ``+n`` then ``-n``.  Rows of a
        pair whose plane another pair already stands for are NaN (see ``kept``).
    offsets : (N, F) ndarray
        ``normals @ x <= offsets`` about the origin.
    kept : (N, P) bool ndarray
        Which pairs stand for their plane (all of them in generic position).
    in_plane : (N, P, k) bool ndarray
        Which generators lie in each pair's plane.
    proj : (N, P, k) ndarray
        ``n_p . h_l`` for each pair's plane normal.
    generators : (N, 3, k) ndarray
        The (canonically oriented) generators the facets were built from.
    generic : (N,) bool ndarray
        States where every plane holds exactly its own pair.
    reducible : (N,) bool ndarray
        States with a zero generator or two parallel ones: their rows are
        meaningless and must be rebuilt from reduced generators.
    """

    normals: NDArray[np.float64]
    offsets: NDArray[np.float64]
    kept: NDArray[np.bool_]
    in_plane: NDArray[np.bool_]
    proj: NDArray[np.float64]
    generators: NDArray[np.float64]
    generic: NDArray[np.bool_]
    reducible: NDArray[np.bool_]


@functools.lru_cache(maxsize=64)
def _tables(k: int):
    """Read-only index tables of the facets of k generators.

    * ``index`` (k, k): the pair number of (i, j), -1 on the diagonal;
    * ``own`` (P, k) bool: each pair's own two generators, ``others`` the rest,
      ``own_inf`` inf on the own ones and 0 elsewhere;
    * ``cross`` (4 P 3,): flat indices into the (3, k) unit generators with
      ``X[0] X[1] - X[2] X[3]`` (X the gathered values, shape (4, P, 3)) equal
      to ``np.cross(u_i, u_j)``: ``a[[1, 2, 0]] b[[2, 0, 1]] - a[[2, 0, 1]] b[[1, 2, 0]]``.
    """
    ii, jj = pairs(k)
    P = ii.size
    rows = np.arange(P)
    index = np.full((k, k), -1, dtype=np.intp)
    index[ii, jj] = index[jj, ii] = rows
    own = np.zeros((P, k), dtype=bool)
    own[rows, ii] = own[rows, jj] = True
    others = ~own
    own_inf = np.where(own, np.inf, 0.0)
    rot1, rot2 = np.array([1, 2, 0]) * k, np.array([2, 0, 1]) * k
    cross = np.stack(
        [rot1 + ii[:, None], rot2 + jj[:, None], rot2 + ii[:, None], rot1 + jj[:, None]]
    ).ravel()
    for arr in (index, own, others, own_inf, cross):
        arr.setflags(write=False)
    return index, own, others, own_inf, cross


@functools.lru_cache(maxsize=16)
def _corner_tables(k: int):
    """Read-only tables of the facet corners of k generators in generic position.

    * ``corners`` (P, 2, 4, k): the coefficients of each pair's own generators
      at the corners of its facets -- on ``+n`` (-,-) (+,-) (+,+) (-,+) in
      (h_i, h_j), counter-clockwise seen from ``+n = u_i x u_j``, and on
      ``-n`` the mirror image, reversed to stay counter-clockwise from outside;
    * ``flip`` (1, 2, 1, 1): +1 on the ``+n`` facets, -1 on the ``-n`` ones.
    """
    ii, jj = pairs(k)
    P = ii.size
    rows = np.arange(P)
    corners = np.zeros((P, 2, 4, k))
    corners[rows, 0, :, ii] = (-1.0, 1.0, 1.0, -1.0)
    corners[rows, 0, :, jj] = (-1.0, -1.0, 1.0, 1.0)
    corners[:, 1] = -corners[:, 0, ::-1]
    flip = np.array([1.0, -1.0]).reshape(1, 2, 1, 1)
    for arr in (corners, flip):
        arr.setflags(write=False)
    return corners, flip


@functools.lru_cache(maxsize=32)
def _generic_planes(N: int, k: int):
    """``in_plane`` and ``kept`` of N zonohedra in generic position (read-only)."""
    own = _tables(k)[1]
    in_plane = np.repeat(own[None], N, axis=0)
    kept = np.ones((N, own.shape[0]), dtype=bool)
    for arr in (in_plane, kept):
        arr.setflags(write=False)
    return in_plane, kept


def zonohedron(
    H: NDArray[np.float64],
    units: NDArray[np.float64],
    norms: NDArray[np.float64],
    tol: NDArray[np.float64],
) -> Zonohedron:
    """Facets of the zonohedra ``{H[i] s : |s|_inf <= 1}``.

    Parameters
    ----------
    H : (N, 3, k) ndarray
        Canonically oriented generators of full rank, k >= 3; states with a
        zero generator or two parallel ones are flagged in ``reducible``.
    units : (N, 3, k) ndarray
        ``H`` divided by its column norms.
    norms : (N, k) ndarray
        Its column norms.
    tol : (N,) ndarray
        Absolute tolerance: a generator no longer than this counts as zero.

    Returns
    -------
    Zonohedron
    """
    N, _, k = H.shape
    ii, jj = pairs(k)
    P = ii.size
    index, own, others, own_inf, cross = _tables(k)
    X = units.reshape(N, 3 * k).take(cross, axis=1).reshape(N, 4, P, 3)
    c = X[:, 0] * X[:, 1] - X[:, 2] * X[:, 3]  # the arithmetic of np.cross, one row per pair
    sin = np.sqrt(_sum(c * c, axis=2))
    # Parallel (or, with NaN units, zero) generators make a state reducible.
    reducible = (_min(sin, axis=1) < ANGLE_TOL) | (_min(norms, axis=1) <= tol)
    nrm = c / (sin + (sin == 0.0))[:, :, None]  # reducible states are rebuilt: no 0/0 here
    proj = nrm @ H  # (N, P, k)
    aproj = abs(proj)
    # A pair's own generators span its plane by construction; others lie in it within ANGLE_TOL.
    third = aproj + own_inf <= ANGLE_TOL * norms[:, None, :]
    coplanar = _any(third.reshape(N, -1), axis=1)
    normals = np.empty((N, P, 2, 3))
    normals[:, :, 0] = nrm
    normals[:, :, 1] = -nrm
    if _any(coplanar):
        coplanar &= ~reducible
        in_plane = third | own
        kept = np.ones((N, P), dtype=bool)
        for s in np.flatnonzero(coplanar):
            kept[s] = _planes_kept(in_plane[s], index)
        off = _sum(np.where(in_plane, 0.0, aproj), axis=2)
        offsets = off[:, :, None] * _BOTH  # the same offset for +n and -n
        normals[~kept] = np.nan
        offsets[~kept] = np.nan
    else:  # generic position: each plane holds its own pair
        if N * P * k <= 1 << 20:
            in_plane, kept = _generic_planes(N, k)
        else:
            in_plane, kept = np.repeat(own[None], N, axis=0), np.ones((N, P), dtype=bool)
        offsets = _sum(aproj * others, axis=2)[:, :, None] * _BOTH
    return Zonohedron(
        normals=normals.reshape(N, 2 * P, 3),
        offsets=offsets.reshape(N, 2 * P),
        kept=kept,
        in_plane=in_plane,
        proj=proj,
        generators=H,
        generic=~coplanar & ~reducible,
        reducible=reducible,
    )


def _planes_kept(in_plane: NDArray[np.bool_], index: NDArray[np.intp]) -> NDArray[np.bool_]:
    """Greedy: the first pair of each group of coplanar generators stands for the plane.

    ``in_plane (P, k)`` of one state, ``index`` the pair numbers.  A plane with
    more than two generators covers every pair among them; a pair covered by
    an earlier plane is dropped.
    """
    kept = np.ones(in_plane.shape[0], dtype=bool)
    for p in np.flatnonzero(in_plane.sum(axis=1) > 2):
        if not kept[p]:
            continue
        members = np.flatnonzero(in_plane[p])
        covered = index[np.ix_(members, members)]
        kept[covered[covered > p]] = False
    return kept


def zonohedron_polygons(z: Zonohedron, s: int, tol: float):
    """Vertices and facet polygons of state ``s`` of a zonohedron stack.

    Returns
    -------
    vertices : (v, 3) ndarray
        About the origin, in order of first appearance along the facets.
    faces : list of (p,) int ndarray
        Per kept facet, in the order of its rows in ``normals``, the vertex
        indices of its polygon, counter-clockwise seen from outside.
    """
    H = z.generators[s]
    k = H.shape[1]
    corners, flip = _corner_tables(k)
    in_plane = z.in_plane[s]
    off_signs = np.where(in_plane, 0.0, np.sign(z.proj[s]))  # (P, k)
    if z.generic[s]:  # every facet a parallelogram of its pair
        signs = (corners + flip * off_signs[:, None, None, :]).reshape(-1, k)
        sizes = None
    else:
        parts = []
        for p in np.flatnonzero(z.kept[s]):
            members = np.flatnonzero(in_plane[p])
            if members.size == 2:
                face = corners[p, 0] + off_signs[p]
            else:
                face = off_signs[p] + _plane_polygon(H, members, z.normals[s, 2 * p], tol)
            parts += [face, -face[::-1]]  # the -n facet: the mirror image
        sizes = np.array([len(f) for f in parts])
        signs = np.concatenate(parts)
    first, number = _first_appearance(signs)
    vertices = signs[first] @ H.T
    if sizes is None:
        faces = list(number.reshape(-1, 4))
    else:
        faces = np.split(number, np.cumsum(sizes)[:-1])
    return vertices, faces


@functools.lru_cache(maxsize=64)
def _key_weights(k: int):
    """Weights that turn a sign vector s (+-1) into the integer sum_l 2^l [s_l > 0]:
    ``s @ half + offset`` with ``half = 2^l / 2`` (exact in floating point for k <= 52)."""
    half = 0.5 * 2.0 ** np.arange(k)
    half.setflags(write=False)
    return half, float(half.sum())


def _first_appearance(signs: NDArray[np.float64]):
    """Distinct rows of sign vectors (+-1) in order of first appearance.

    Returns the row index of each distinct row's first appearance, and for
    every row the number of its distinct row.
    """
    C, k = signs.shape
    rows = np.arange(C)
    if k <= 52:
        half, offset = _key_weights(k)
        keys = signs @ half + offset
        if k <= 14:  # a table over all 2^k keys: the first row with each key
            keys = keys.astype(np.intp)
            first = np.full(1 << k, C)
            np.minimum.at(first, keys, rows)
            owner = first.take(keys)
            is_first = owner == rows
            return np.flatnonzero(is_first), (np.add.accumulate(is_first) - 1).take(owner)
    else:
        packed = np.ascontiguousarray(np.packbits(signs > 0, axis=1, bitorder="little"))
        keys = packed.view(np.dtype((np.void, packed.shape[1])))[:, 0]
    _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
    order = np.argsort(first)
    number = np.empty(order.size, dtype=np.intp)
    number[order] = np.arange(order.size)
    return first[order], number[inverse.reshape(-1)]


def _plane_polygon(H, members, normal, tol: float) -> NDArray[np.float64]:
    """Sign vectors (p, k) of the CCW polygon (seen from ``normal``) of coplanar generators."""
    units = H[:, members] / np.sqrt(np.sum(H[:, members] ** 2, axis=0))
    e1 = units[:, 0]
    e2 = np.cross(normal, e1)  # (e1, e2, normal) right-handed: CCW seen from +normal
    local = np.stack([e1, e2]) @ H[:, members]
    z = zonogon(local[None], np.sqrt(_sum(local * local, axis=0))[None], np.array([tol]))
    member_signs = zonogon_signs(z)[0]
    out = np.zeros((member_signs.shape[0], H.shape[1]))
    out[:, members] = member_signs
    return out
