"""Zonotopes in m >= 4 dimensions: facets from (m - 1)-subsets of generators, for a stack.

Every (m - 1)-subset T of reduced generators (none zero, no two parallel)
that is linearly independent spans a hyperplane.  Its normal is the
generalized cross product of the subset's unit generators ``u_t``: the
cofactors

.. math:: n_j = (-1)^j \\det U_T^{(j)},

``U_T`` the (m, m - 1) matrix of the ``u_t`` and ``U_T^{(j)}`` it without row
j, so that ``n . x = +-det [U_T, x]`` vanishes on the subset; ``|n|`` is the
(m - 1)-volume spanned by the ``u_t`` (in 3-D, the sine of the pair).  Each
hyperplane contributes the two facets ``+-n / |n|`` with offset
``sum_l |n . h_l| / |n|``, the support function in that direction.  In
generic position (no m - 1 generators dependent, no m in one hyperplane) the
k generators give ``2 C(k, m - 1)`` facets, in subset order (lexicographic,
:func:`subsets`; ``+n`` then ``-n``), each the parallelotope
``sum_{l not in T} sign(n . h_l) h_l + sum_{t in T} [-1, 1] h_t``.

Degenerate cases, as in 3-D (:mod:`._zonohedron`):

* *Dependent subsets* (``|n| < ANGLE_TOL``) span no hyperplane: they are
  skipped (their rows are NaN).  Every facet hyperplane is spanned by an
  independent subset of the generators in it.
* *More than m - 1 generators in one hyperplane.*  A generator within
  ``ANGLE_TOL`` of a subset's hyperplane (``|n . u_l| <= ANGLE_TOL``) lies in
  it.  The subsets of one hyperplane are grouped greedily in subset order:
  the first one stands for the hyperplane, every later subset of its members
  is dropped, and its facet is the (m - 1)-D zonotope of all the members.
  The offset is still the support function, so every facet supports the
  zonotope.
* *Zero or parallel generators* flag the state ``reducible``: it is rebuilt
  from merged generators (:mod:`._generators`, :mod:`._batch`).
* *All generators in one hyperplane* within ``ANGLE_TOL`` (full rank by the
  SVD, but only just) flag the state ``flat``: it is built in its affine hull.
* *Nearly dependent subsets* (``|n|`` just above ``ANGLE_TOL``) give sliver
  facets whose normals carry a relative error of about ``1e-16 / |n|``, so
  membership of another generator in their hyperplane is decided to that
  precision only; skipping those just below it loses slivers of about that
  width.  The facets stay supporting, and the polytope is exact to within a
  few ``ANGLE_TOL`` times the summed generator lengths (the tests measure
  ``4e-9`` of it at ``1e-8`` rad).

Vertices (computed only on request: their number grows as ``k^(m - 1)``) are
named by their sign vectors, as in 3-D: every vertex of a zonotope of reduced
generators is ``sum_l s_l h_l`` for one sign vector s, and it is a corner of
every facet through it with the same s.  The corners of all facets -- the
``2^(m - 1)`` corners of a parallelotope facet, or the vertices of the
(m - 1)-D zonotope of a hyperplane's members, found by the same construction
one dimension down -- are merged exactly, by their sign vectors.

Memory: the work runs over blocks of states and subsets
(:func:`~._zonohedron.blocks`), bounded by ``BLOCK`` elements; the rest is the
size of the facets themselves.
"""

from __future__ import annotations

import functools
from itertools import combinations
from math import comb
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from ._generators import ANGLE_TOL, column_norms, merge_parallel, own_tables, pairwise_sines
from ._polygon import zonogon, zonogon_signs
from ._zonohedron import _first_appearance, _keys, blocks

__all__ = ["Hyperzonotope", "hyperplane_vertices", "hyperplanes", "subsets", "vertex_signs"]

_sum, _any, _min = np.add.reduce, np.logical_or.reduce, np.minimum.reduce


class Hyperzonotope(NamedTuple):
    """Facets of a stack of m-D zonotopes centred at the origin.

    Attributes
    ----------
    normals : (N, 2 S, m) ndarray
        Unit outward normals, ``S = C(k, m - 1)``: per subset (in
        :func:`subsets` order) the facet ``+n`` then ``-n``.  Rows of a
        dependent subset, or of one whose hyperplane another subset stands
        for, are NaN (see ``dropped``).
    offsets : (N, 2 S) ndarray
        ``normals @ x <= offsets`` about the origin.
    dropped : (N, S) bool ndarray or None
        Which subsets give no facet; None when all of them do.
    planes : dict of int to dict of int to (k,) bool ndarray
        For the states with more than m - 1 generators in a hyperplane: the
        subsets that stand for such a hyperplane, and which generators lie in it.
    generators : (N, m, k) ndarray
        The generators the facets were built from.
    generic : (N,) bool ndarray
        States where every subset spans a hyperplane holding only its own generators.
    reducible : (N,) bool ndarray
        States with a zero generator or two parallel ones: their rows are
        meaningless and must be rebuilt from reduced generators.
    flat : (N,) bool ndarray
        States whose generators all lie in one hyperplane within ``ANGLE_TOL``.
    """

    normals: NDArray[np.float64]
    offsets: NDArray[np.float64]
    dropped: NDArray[np.bool_] | None
    planes: dict[int, dict[int, NDArray[np.bool_]]]
    generators: NDArray[np.float64]
    generic: NDArray[np.bool_]
    reducible: NDArray[np.bool_]
    flat: NDArray[np.bool_]


@functools.lru_cache(maxsize=64)
def subsets(k: int, r: int) -> NDArray[np.intp]:
    """The r-subsets of k generators, ``(C(k, r), r)``, each sorted, in lexicographic order.

    The order of :func:`itertools.combinations` (for r = 2 that of
    ``numpy.triu_indices``, the pair order of :mod:`._zonohedron`).  Read-only.
    """
    out = np.array(list(combinations(range(k), r)), dtype=np.intp).reshape(-1, r)
    out.setflags(write=False)
    return out


@functools.lru_cache(maxsize=8)
def _laplace_tables(m: int):
    """Per column j of an (m, m - 1) matrix, the tables of the Laplace expansion of its minors.

    Entry ``j - 1`` (j = 2 .. m - 1) is ``(rows, sub, sign)``: for each
    (j)-subset R of the m rows (in ``combinations`` order), the rows ``R[t]``
    ``(C(m, j), j)``, the number of ``R`` without ``R[t]`` among the
    (j - 1)-subsets, and the signs ``(-1)^(t + j - 1)`` of the expansion along
    column j - 1.  Read-only.
    """
    tables = []
    number = {(i,): i for i in range(m)}
    for j in range(2, m):
        subsets_j = list(combinations(range(m), j))
        rows = np.array(subsets_j, dtype=np.intp)
        sub = np.array([[number[R[:t] + R[t + 1 :]] for t in range(j)] for R in subsets_j])
        sign = (-1.0) ** (np.arange(j) + j - 1)
        for arr in (rows, sub, sign):
            arr.setflags(write=False)
        tables.append((rows, sub, sign))
        number = {R: i for i, R in enumerate(subsets_j)}
    # The (m - 1)-subsets in combinations order leave out rows m - 1, ..., 0.
    return tables


def _cofactors(X: NDArray[np.float64]) -> NDArray[np.float64]:
    """``n_j = (-1)^j det X^{(j)}`` of stacked ``X (m, m - 1, ...)``: shape ``(m, ...)``.

    The maximal minors are built column by column by Laplace expansion along
    the last column (every j x j minor of the first j columns from the
    (j - 1) x (j - 1) ones): ``sum_j j C(m, j)`` products, a few hundred
    numpy operations for m = 6 -- far cheaper than m LU factorizations.
    """
    m = X.shape[0]
    minors = X[:, 0]  # (m, ...): the 1 x 1 minors of column 0
    for j, (rows, sub, sign) in enumerate(_laplace_tables(m), start=1):
        column = X[:, j]
        nxt = column[rows[:, 0]]
        nxt *= minors[sub[:, 0]]
        if sign[0] < 0:
            np.negative(nxt, out=nxt)
        term = np.empty_like(nxt)
        for t in range(1, j + 1):
            np.multiply(column[rows[:, t]], minors[sub[:, t]], out=term)
            (np.add if sign[t] > 0 else np.subtract)(nxt, term, out=nxt)
        minors = nxt
    # minors[i] leaves out row m - 1 - i; n_j = (-1)^j minor without row j.
    out = minors[::-1].copy()
    out[1::2] *= -1.0
    return out


@functools.lru_cache(maxsize=16)
def _membership(k: int, r: int) -> NDArray[np.intp]:
    """Read-only (k, C(k, r)): 1 where generator l is in subset t (in :func:`subsets` order)."""
    T = subsets(k, r)
    table = np.zeros((k, T.shape[0]), dtype=np.intp)
    table[T, np.arange(T.shape[0])[:, None]] = 1
    table.setflags(write=False)
    return table


def hyperplanes(
    H: NDArray[np.float64],
    norms: NDArray[np.float64],
    tol: NDArray[np.float64],
    *,
    reduced: bool = False,
) -> Hyperzonotope:
    """Facets of the zonotopes ``{H[i] s : |s|_inf <= 1}`` in m >= 2 dimensions.

    Written for m >= 4 (:mod:`._polygon` and :mod:`._zonohedron` build m = 2
    and 3 with their closed-form data); correct for any m >= 2, which the
    vertex enumeration uses one dimension down.

    Parameters
    ----------
    H : (N, m, k) ndarray
        Generators of full rank, k >= m; states with a zero generator or two
        parallel ones are flagged in ``reducible``.
    norms : (N, k) ndarray
        Their column norms.
    tol : (N,) ndarray
        Absolute tolerance: a generator no longer than this counts as zero.
    reduced : bool, default False
        The generators are reduced already (:func:`~._generators.merge_parallel`):
        flag no state.

    Returns
    -------
    Hyperzonotope
    """
    N, m, k = H.shape
    r = m - 1
    T = subsets(k, r)
    S = T.shape[0]
    units = H / (norms + (norms == 0.0))[:, None, :]  # zero generators: reducible
    limit = ANGLE_TOL * norms
    normals = np.empty((N, S, 2, m))
    offsets = np.empty((N, S, 2))
    if reduced:
        reducible = np.zeros(N, dtype=bool)
    else:
        reducible = _min(norms, axis=1, initial=np.inf) <= tol
    checked = reducible | reduced  # states whose pairs need no parallel test (any more)
    generic = np.ones(N, dtype=bool)
    flat = np.zeros(N, dtype=bool)
    dropped: NDArray[np.bool_] | None = None
    planes: dict[int, dict[int, NDArray[np.bool_]]] = {}
    for rows, cols in blocks(N, S, comb(m, m // 2) + m * r + k):
        X = units[rows][:, :, T[cols]].transpose(1, 3, 0, 2)  # (m, r, n, p): U_T per subset
        cof = np.moveaxis(_cofactors(X), 0, 2)  # (n, p, m)
        vol = np.sqrt(_sum(cof * cof, axis=2))
        nrm = cof / (vol + (vol == 0.0))[:, :, None]
        aproj = abs(nrm @ H[rows])  # (n, p, k)
        block = normals[rows, cols]
        block[:, :, 0] = nrm
        np.negative(nrm, out=block[:, :, 1])
        # The support function of the computed normal, own subset included (round-off there).
        offsets[rows, cols] = _sum(aproj, axis=2)[:, :, None]
        dependent = vol < ANGLE_TOL
        own, own_inf = own_tables(k, T[cols])
        third = (aproj + own_inf <= limit[rows][:, None, :]) & ~dependent[:, :, None]
        flagged = _any(third, axis=2)
        odd = _any(dependent, axis=1) | _any(flagged, axis=1)
        if not _any(odd):
            continue
        generic[rows] &= ~odd
        if dropped is None:
            dropped = np.zeros((N, S), dtype=bool)
        dropped[rows, cols] |= dependent
        # Two parallel generators make every subset holding both dependent: test those states.
        for s in rows.start + np.flatnonzero(_any(dependent, axis=1)):
            if not checked[s]:
                checked[s] = True
                sines = pairwise_sines(units[s])
                reducible[s] = _any(np.triu(sines < ANGLE_TOL, 1), axis=None)
        # In subset order, across the states at once: a flagged subset that no earlier one
        # covers stands for its hyperplane, and drops every later subset of its members.
        for t in np.flatnonzero(_any(flagged, axis=0)):
            number = cols.start + int(t)
            live = np.flatnonzero(flagged[:, t] & ~dropped[rows, number] & ~reducible[rows])
            if live.size == 0:
                continue
            members = third[live, t] | own[t]  # (live, k)
            states = rows.start + live
            flat[states] |= np.logical_and.reduce(members, axis=1)
            for s, row in zip(states.tolist(), members):
                planes.setdefault(s, {})[number] = row
            later = _membership(k, r)[:, number + 1 :]  # (k, S - number - 1)
            dropped[states, number + 1 :] |= members.astype(np.intp) @ later == r
    generic &= ~reducible
    flat &= ~reducible
    for s in np.flatnonzero(reducible):
        planes.pop(int(s), None)
    if dropped is not None:
        normals[dropped] = np.nan
        offsets[dropped] = np.nan
    return Hyperzonotope(
        normals=normals.reshape(N, 2 * S, m),
        offsets=offsets.reshape(N, 2 * S),
        dropped=dropped,
        planes=planes,
        generators=H,
        generic=generic,
        reducible=reducible,
        flat=flat,
    )


@functools.lru_cache(maxsize=16)
def _corners(r: int) -> NDArray[np.float64]:
    """Read-only (2^r, r): every sign vector of r coefficients."""
    out = 1.0 - 2.0 * ((np.arange(1 << r)[:, None] >> np.arange(r)) & 1)
    out.setflags(write=False)
    return out


def hyperplane_vertices(z: Hyperzonotope, s: int, tol: float) -> NDArray[np.float64]:
    """Vertices about the origin of state ``s`` (reduced, not flat), shape (v, m).

    In order of first appearance along the facets (subset order).
    """
    return _vertex_signs(z, s, tol) @ z.generators[s].T


def _vertex_signs(z: Hyperzonotope, s: int, tol: float) -> NDArray[np.float64]:
    """The sign vectors (v, k) of the vertices of state ``s``: the facets' corners, merged."""
    H = z.generators[s]
    m, k = H.shape
    T = subsets(k, m - 1)
    S = T.shape[0]
    keep = np.arange(S) if z.dropped is None else np.flatnonzero(~z.dropped[s])
    planes = z.planes.get(s, {})
    plus = z.normals[s].reshape(S, 2, m)[:, 0]
    C = _corners(m - 1)
    parts = []
    plain = keep[[int(t) not in planes for t in keep]] if planes else keep
    for _, cols in blocks(1, plain.size, 2 * C.shape[0] * k):
        idx = plain[cols]
        p = idx.size
        base = np.sign(plus[idx] @ H)  # (p, k): the coefficients off the subset
        base[np.arange(p)[:, None], T[idx]] = 0.0
        face = np.repeat(base[:, None, :], C.shape[0], axis=1)  # (p, 2^(m-1), k)
        face[np.arange(p)[:, None, None], np.arange(C.shape[0])[None, :, None], T[idx][:, None]] = C
        face = face.reshape(-1, k)
        parts += [face, -face]  # the -n facet: the mirror image
    for number, inside in planes.items():
        members = np.flatnonzero(inside)
        base = np.sign(plus[number] @ H)
        base[members] = 0.0
        face = base + _plane_signs(H, members, tol)
        parts += [face, -face]
    signs = np.concatenate(parts) if parts else np.zeros((0, k))
    first, _ = _first_appearance(_keys(signs, True), k, True)
    return signs[first]


def _plane_signs(H: NDArray[np.float64], members: NDArray[np.intp], tol: float):
    """Sign vectors (v, k) of the vertices of the (m - 1)-D zonotope of ``H[:, members]``."""
    G = H[:, members]
    basis = np.linalg.svd(G)[0][:, : H.shape[0] - 1]  # the hyperplane the members span
    member_signs = vertex_signs(basis.T @ G, tol)
    out = np.zeros((member_signs.shape[0], H.shape[1]))
    out[:, members] = member_signs
    return out


def vertex_signs(G: NDArray[np.float64], tol: float) -> NDArray[np.float64]:
    """The coefficients (v, p) of the vertices of ``{G s : |s|_inf <= 1}``, ``G (d, p)``.

    Parallel generators are merged (:func:`~._generators.merge_parallel`) and
    share their group's coefficient (0 for a dropped zero generator); the
    reduced generators are taken as spanning their d dimensions (the members of
    a facet hyperplane do) or as independent when there are at most d of them.
    """
    d = G.shape[0]
    R, group, orient = merge_parallel(G, tol)
    q = R.shape[1]
    if q <= d:  # independent generators: every corner is a vertex
        group_signs = _corners(q)
    elif d == 2:
        z = zonogon(R[None], column_norms(R)[None], np.array([tol]))
        group_signs = zonogon_signs(z)[0]
    else:
        z = hyperplanes(R[None], column_norms(R)[None], np.array([tol]), reduced=True)
        group_signs = _vertex_signs(z, 0, tol)
    return np.where(group >= 0, group_signs[:, np.maximum(group, 0)] * orient, 0.0)
