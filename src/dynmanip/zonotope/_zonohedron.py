"""3-D zonotopes (zonohedra): facets, vertices and facet polygons, for a stack.

Every pair of reduced generators (none zero, no two parallel) spans a plane
with unit normal ``n = u_i x u_j``; each plane contributes the two facets
``+-n`` with offset ``sum_l |n . h_l|``, the support function in direction
n (the pair's own terms are zero up to round-off).  In
generic position no third generator lies in a plane, the k generators give
``k (k - 1)`` facets in pair order, and each facet is the parallelogram
``sum_{l off} sign(n . h_l) h_l +- h_i +- h_j``.

Degenerate cases:

* *Coplanar generators.*  A generator within ``ANGLE_TOL`` of a pair's plane
  (``|n . u_l| <= ANGLE_TOL``) lies in it.  The pairs of one plane are
  grouped greedily in pair order: the first pair stands for the plane, every
  later pair of two of its generators is dropped, and its facet is the 2-D
  zonotope of all the plane's generators (merged where they are parallel
  within the plane).  The offset is still the support function, so every
  facet supports the zonotope.
* *Near-parallel generators* that are not merged (``|u x v|`` between
  ``ANGLE_TOL`` and about ``1e-6``) give sliver facets of width about
  ``|u x v| |h|``: they are facets of the zonotope, and their vertices come
  in pairs that close to each other.  Their normals are computed from a
  nearly singular cross product (relative error about ``1e-16 / |u x v|``),
  so membership of a third generator in such a plane is decided to that
  precision only; the facets stay supporting and the polytope is exact to
  within about ``ANGLE_TOL`` times the summed generator lengths.

Vertices are named by their sign vectors: a vertex of a zonotope is
``sum_l s_l h_l`` for one sign vector s, and the corner of every facet through
it has the same s.  So the corners of all facets are merged into vertices
exactly, by their sign vectors, with no distance tolerance.  (Beyond 52
generators the sign vectors are compared through a 128-bit hash, checked
against the corners' positions; a collision falls back to the packed sign
bits.)

Memory: everything runs over blocks of states and generator pairs
(:func:`blocks`), so no array holds a value per (state, pair, generator):
the work arrays are bounded by ``BLOCK`` elements and the rest is O(k^2) per
state, the size of the facets themselves.
"""

from __future__ import annotations

import functools
from collections.abc import Iterator
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from ._generators import ANGLE_TOL, column_norms, merge_parallel, own_tables, pairs
from ._polygon import zonogon, zonogon_signs

__all__ = ["BLOCK", "Zonohedron", "blocks", "pair_numbers", "zonohedron", "zonohedron_polygons"]

_sum, _any, _min = np.add.reduce, np.logical_or.reduce, np.minimum.reduce  # without wrappers

BLOCK = 1 << 20
"""Most elements of a work array with one value per (state, pair, generator): 8 MB of floats.
A 7-joint arm's stack of 4096 states is one block; a 200-joint arm's state is 31."""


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
    kept : (N, P) bool ndarray or None
        Which pairs stand for their plane; None when all of them do (no state
        has three coplanar generators).
    planes : dict of int to dict of int to (p,) int ndarray
        For the states with coplanar generators: the pairs that stand for a
        plane of three or more generators, and those generators.
    generators : (N, 3, k) ndarray
        The (canonically oriented) generators the facets were built from.
    generic : (N,) bool ndarray
        States where every plane holds exactly its own pair.
    reducible : (N,) bool ndarray
        States with a zero generator or two parallel ones: their rows are
        meaningless and must be rebuilt from reduced generators.
    flat : (N,) bool ndarray
        States whose generators all lie in one plane within ``ANGLE_TOL``
        (full rank by the SVD, but only just): their two facets bound no
        solid, and they must be built as flat zonotopes.
    """

    normals: NDArray[np.float64]
    offsets: NDArray[np.float64]
    kept: NDArray[np.bool_] | None
    planes: dict[int, dict[int, NDArray[np.intp]]]
    generators: NDArray[np.float64]
    generic: NDArray[np.bool_]
    reducible: NDArray[np.bool_]
    flat: NDArray[np.bool_]


def blocks(N: int, P: int, width: int) -> Iterator[tuple[slice, slice]]:
    """Blocks ``(states, pairs)`` covering N states x P pairs, ``states * pairs * width <= BLOCK``.

    A state's pairs stay in one block when they fit; otherwise the blocks run
    over one state at a time, its pairs in order (at least one pair a block).
    """
    per_state = P * max(width, 1)
    if per_state <= BLOCK:
        step = max(1, BLOCK // max(per_state, 1))
        for start in range(0, N, step):
            yield slice(start, min(N, start + step)), slice(0, P)
    else:
        step = max(1, BLOCK // max(width, 1))
        for s in range(N):
            for start in range(0, P, step):
                yield slice(s, s + 1), slice(start, min(P, start + step))


def pair_numbers(members: NDArray[np.intp], k: int) -> NDArray[np.intp]:
    """The numbers (``numpy.triu_indices`` order) of the pairs among sorted ``members``."""
    a, b = np.triu_indices(members.size, 1)
    i, j = members[a], members[b]
    return i * (2 * k - i - 1) // 2 + (j - i - 1)


@functools.lru_cache(maxsize=64)
def _cross_index(k: int) -> NDArray[np.intp]:
    """Read-only (4, P, 3) flat indices into the (3, k) unit generators.

    With X the gathered values, ``X[0] X[1] - X[2] X[3]`` is ``np.cross(u_i, u_j)``
    for each pair: ``a[[1, 2, 0]] b[[2, 0, 1]] - a[[2, 0, 1]] b[[1, 2, 0]]``.
    """
    ii, jj = pairs(k)
    rot1, rot2 = np.array([1, 2, 0]) * k, np.array([2, 0, 1]) * k
    cross = np.stack(
        [rot1 + ii[:, None], rot2 + jj[:, None], rot2 + ii[:, None], rot1 + jj[:, None]]
    )
    cross.setflags(write=False)
    return cross


@functools.lru_cache(maxsize=32)
def _own_tables(k: int, start: int, stop: int):
    """Read-only ``own`` (p, k) bool (each pair's own two generators) and ``own_inf`` (inf
    on the own ones, 0 elsewhere) for the pairs ``start:stop``."""
    ii, jj = pairs(k)
    own, own_inf = own_tables(k, np.column_stack([ii[start:stop], jj[start:stop]]))
    for arr in (own, own_inf):
        arr.setflags(write=False)
    return own, own_inf


def _own(k: int, cols: slice):
    """:func:`_own_tables` of a block of pairs (cached only while small)."""
    if (cols.stop - cols.start) * k <= 1 << 16:
        return _own_tables(k, cols.start, cols.stop)
    return _own_tables.__wrapped__(k, cols.start, cols.stop)


def zonohedron(
    H: NDArray[np.float64],
    units: NDArray[np.float64],
    norms: NDArray[np.float64],
    tol: NDArray[np.float64],
    *,
    reduced: bool = False,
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
    reduced : bool, default False
        The generators are reduced already (:func:`~._generators.merge_parallel`):
        flag no state.

    Returns
    -------
    Zonohedron
    """
    N, _, k = H.shape
    P = k * (k - 1) // 2
    cross = _cross_index(k)
    unit_rows = units.reshape(N, 3 * k)
    limit = ANGLE_TOL * norms
    normals = np.empty((N, P, 2, 3))
    offsets = np.empty((N, P, 2))
    sin_min = np.full(N, np.inf)
    flat = np.zeros(N, dtype=bool)
    covered: NDArray[np.bool_] | None = None
    planes: dict[int, dict[int, NDArray[np.intp]]] = {}
    whole = N * P * k <= BLOCK  # the common case: one block (no generator to drive)
    for rows, cols in ((slice(0, N), slice(0, P)),) if whole else blocks(N, P, k):
        n, p = rows.stop - rows.start, cols.stop - cols.start
        X = unit_rows[rows].take(cross[:, cols].ravel(), axis=1).reshape(n, 4, p, 3)
        c = X[:, 0] * X[:, 1] - X[:, 2] * X[:, 3]  # the arithmetic of np.cross, one row per pair
        sin = np.sqrt(_sum(c * c, axis=2))
        np.minimum(sin_min[rows], _min(sin, axis=1), out=sin_min[rows])
        nrm = c / (sin + (sin == 0.0))[:, :, None]  # reducible states are rebuilt: no 0/0 here
        aproj = abs(nrm @ H[rows])  # (n, p, k)
        own, own_inf = _own(k, cols)
        block = normals[rows, cols]
        block[:, :, 0] = nrm
        np.negative(nrm, out=block[:, :, 1])
        # The support function of the computed normal, own pair included: |n . h_i| is round-off
        # (1e-16 |h_i|) for a well-conditioned pair, but about 1e-16 / |u_i x u_j| of it for
        # two generators at an angle just above ANGLE_TOL, whose cross product is that coarse.
        offsets[rows, cols] = _sum(aproj, axis=2)[:, :, None]
        # A pair's own generators span its plane by construction; others lie in it within ANGLE_TOL.
        third = aproj + own_inf <= limit[rows][:, None, :]
        flagged = _any(third, axis=2)
        if not _any(flagged, axis=None):
            continue
        if covered is None:
            covered = np.zeros((N, P), dtype=bool)
        for r, q in zip(*np.nonzero(flagged)):  # in pair order within each state
            s, pair = rows.start + int(r), cols.start + int(q)
            if covered[s, pair] or (not reduced and sin_min[s] < ANGLE_TOL):
                continue
            members = np.flatnonzero(third[r, q] | own[q])
            planes.setdefault(s, {})[pair] = members
            flat[s] |= members.size == k
            numbers = pair_numbers(members, k)
            covered[s, numbers[numbers > pair]] = True
    if reduced:
        reducible = np.zeros(N, dtype=bool)
    else:
        reducible = (sin_min < ANGLE_TOL) | (_min(norms, axis=1, initial=np.inf) <= tol)
    generic = ~reducible
    kept = None
    if covered is not None:
        for s in np.flatnonzero(reducible):
            planes.pop(int(s), None)
        generic[list(planes)] = False
        flat &= ~reducible
        covered[reducible] = False
        kept = ~covered
        normals[covered] = np.nan
        offsets[covered] = np.nan
    return Zonohedron(
        normals=normals.reshape(N, 2 * P, 3),
        offsets=offsets.reshape(N, 2 * P),
        kept=kept,
        planes=planes,
        generators=H,
        generic=generic,
        reducible=reducible,
        flat=flat,
    )


# The own generators' coefficients at the corners of a pair's facets: on +n
# (-,-) (+,-) (+,+) (-,+) in (h_i, h_j), counter-clockwise seen from +n = u_i x u_j;
# on -n the mirror image, reversed to stay counter-clockwise from outside.
_CORNER_I = np.array([[-1.0, 1.0, 1.0, -1.0], [1.0, -1.0, -1.0, 1.0]])
_CORNER_J = np.array([[-1.0, -1.0, 1.0, 1.0], [-1.0, -1.0, 1.0, 1.0]])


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
    k = z.generators.shape[2]
    found = _corners(z, s, tol, exact=k <= 52)
    if found is None:  # a hash collision: name the corners by their sign bits
        found = _corners(z, s, tol, exact=True)
    first, number, positions, sizes = found
    vertices = positions[first]
    if sizes is None:
        faces = list(number.reshape(-1, 4))
    else:
        faces = np.split(number, np.cumsum(sizes)[:-1])
    return vertices, faces


def _corners(z: Zonohedron, s: int, tol: float, exact: bool):
    """The corners of every kept facet of state ``s``, merged by their sign vectors.

    Returns ``(first, number, positions, sizes)``: the first corner of each
    vertex, every corner's vertex number, every corner's position and the
    number of corners of each facet (None when all are parallelograms) -- or
    None when two corners with the same hash are not at the same place.
    """
    H = z.generators[s]
    k = H.shape[1]
    ii, jj = pairs(k)
    P = ii.size
    kept = None if z.kept is None else z.kept[s]
    planes = z.planes.get(s, {})
    plus = z.normals[s].reshape(P, 2, 3)[:, 0]
    keys, positions, sizes = [], [], []
    for _, cols in blocks(1, P, 8 * k):
        idx = np.arange(cols.start, cols.stop)
        if kept is not None:
            idx = idx[kept[idx]]
        if idx.size == 0:
            continue
        rows = np.arange(idx.size)
        off = np.sign(plus[idx] @ H)  # (p, k)
        off[rows, ii[idx]] = 0.0
        off[rows, jj[idx]] = 0.0
        signs = np.empty((idx.size, 2, 4, k))
        signs[:, 0] = off[:, None, :]
        signs[:, 1] = -off[:, None, :]
        signs[rows, :, :, ii[idx]] = _CORNER_I
        signs[rows, :, :, jj[idx]] = _CORNER_J
        signs = signs.reshape(idx.size, 8, k)
        if planes:
            parts, part_sizes = [], []
            for r, pair in enumerate(idx):
                members = planes.get(int(pair))
                if members is None:
                    parts.append(signs[r])
                    part_sizes += [4, 4]
                    continue
                base = off[r].copy()
                base[members] = 0.0
                face = base + _plane_polygon(H, members, plus[pair], tol)
                parts += [face, -face[::-1]]  # the -n facet: the mirror image
                part_sizes += [len(face), len(face)]
            block = np.concatenate(parts)
            sizes += part_sizes
        else:  # every facet a parallelogram of its pair
            block = signs.reshape(-1, k)
        keys.append(_keys(block, exact))
        positions.append(block @ H.T)
    positions = np.concatenate(positions) if positions else np.zeros((0, 3))
    keys = np.concatenate(keys) if keys else np.zeros(0)
    first, number = _first_appearance(keys, k, exact)
    if not exact:
        scale = float(_sum(column_norms(H)))
        if np.max(abs(positions - positions[first][number]), initial=0.0) > 1e-12 * scale:
            return None
    return first, number, positions, (np.array(sizes) if planes else None)


@functools.lru_cache(maxsize=64)
def _key_weights(k: int):
    """Weights that turn a sign vector s (+-1) into the integer sum_l 2^l [s_l > 0]:
    ``s @ half + offset`` with ``half = 2^l / 2`` (exact in floating point for k <= 52)."""
    half = 0.5 * 2.0 ** np.arange(k)
    half.setflags(write=False)
    return half, float(half.sum())


@functools.lru_cache(maxsize=16)
def _hash_weights(k: int) -> NDArray[np.uint64]:
    """(k, 2) random 64-bit weights (fixed seed) of the 128-bit hash of a sign vector."""
    w = np.random.default_rng(0x5EED).integers(0, 2**64, size=(k, 2), dtype=np.uint64)
    w.setflags(write=False)
    return w


def _keys(signs: NDArray[np.float64], exact: bool):
    """A key per row of sign vectors (+-1, or 0 for none): equal rows, equal keys."""
    C, k = signs.shape
    if k <= 52:  # the integer of the positive bits, exact in floating point
        half, offset = _key_weights(k)
        return signs @ half + offset
    bits = signs > 0
    if exact:
        packed = np.ascontiguousarray(np.packbits(bits, axis=1, bitorder="little"))
        return packed.view(np.dtype((np.void, packed.shape[1])))[:, 0]
    hashed = np.ascontiguousarray(bits.astype(np.uint64) @ _hash_weights(k))  # wraps mod 2^64
    return hashed.view(np.dtype((np.void, 16)))[:, 0]


def _first_appearance(keys, k: int, exact: bool):
    """Distinct keys in order of first appearance.

    Returns the index of each distinct key's first appearance, and for every
    key the number of its distinct key.
    """
    C = keys.shape[0]
    rows = np.arange(C)
    if k <= 14:  # a table over all 2^k keys: the first row with each key
        keys = keys.astype(np.intp)
        first = np.full(1 << k, C)
        np.minimum.at(first, keys, rows)
        owner = first.take(keys)
        is_first = owner == rows
        return np.flatnonzero(is_first), (np.add.accumulate(is_first) - 1).take(owner)
    _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
    order = np.argsort(first)
    number = np.empty(order.size, dtype=np.intp)
    number[order] = np.arange(order.size)
    return first[order], number[inverse.reshape(-1)]


def _plane_polygon(H, members, normal, tol: float) -> NDArray[np.float64]:
    """Sign vectors (p, k) of the CCW polygon (seen from ``normal``) of coplanar generators.

    The generators ``H[:, members]`` are taken in the plane's coordinates and
    reduced there (:func:`~._generators.merge_parallel`): two of them that are
    not parallel in space can be parallel within the plane.  Merged
    generators share their group's coefficient.
    """
    Hm = H[:, members]
    units = Hm / column_norms(Hm)
    e1 = units[:, 0]
    e2 = np.cross(normal, e1)  # (e1, e2, normal) right-handed: CCW seen from +normal
    local = np.stack([e1, e2]) @ Hm
    reduced, group, orient = merge_parallel(local, tol)
    z = zonogon(reduced[None], column_norms(reduced)[None], np.array([tol]))
    group_signs = zonogon_signs(z)[0]  # (2 p, p)
    member_signs = np.where(group >= 0, group_signs[:, np.maximum(group, 0)] * orient, 0.0)
    out = np.zeros((member_signs.shape[0], H.shape[1]))
    out[:, members] = member_signs
    return out
