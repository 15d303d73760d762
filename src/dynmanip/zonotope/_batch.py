"""The one zonotope construction, for a stack: :func:`zonotope_batch` and its result.

:func:`zonotope_batch` builds the facets of N zonotopes ``G (N, m, k)`` at
once from the generators directly (no linear program, no generic convex
hull): :mod:`._polygon` in 2-D, :mod:`._zonohedron` in 3-D,
:mod:`._hyperplanes` in 4-D and up; :func:`zonotope` is the same
construction for a stack of one.  Degenerate cases are normal
cases: zero generators are dropped and parallel ones merged
(:mod:`._generators`), and when the generators span fewer than ``m``
dimensions (a rank-deficient J M^-1 L, e.g. at a singularity; or fewer than m
generators left after merging; or, in m >= 3, all of them within
``ANGLE_TOL`` of one hyperplane) the zonotope is
*flat*: it is built in its affine hull and the directions normal to that hull
appear as pairs of facets ``w . x <= w . c + t`` and ``-w . x <= -w . c + t`` --
an equality written as two inequalities -- so that ``normals @ x <= offsets``
still describes the set.  ``t = sum_l |w . g_l|`` is the support value: 0 for
exactly flat generators, at most ``sqrt(k) RANK_RTOL`` times the largest
singular value when the rank tolerance flattened a thin zonotope, so that
every point of the zonotope satisfies every facet.  The vertices of a flat
zonotope are those of its projection onto the affine hull.

What "exact" means here: with the generators merged as :mod:`._generators`
describes (parallel within ``ANGLE_TOL``) and the rank decided by
``RANK_RTOL``, the facets are the zonotope's own (every facet's offset is the
support function in its normal, so the facets contain the zonotope; no facet
of it is missing beyond a plane grouped with another within ``ANGLE_TOL``),
and every vertex is a point ``c + G s`` (``|s|_inf <= 1``) of the zonotope: a
corner of the box image, but for the coefficient 0 of a dropped zero
generator (and, for a flat zonotope, the projection onto its hull).  The support
function of the vertices equals ``d . c + sum_l |d . g_l|`` within about
``ANGLE_TOL`` times ``sum_l |g_l|`` in every direction d; the tests check
this against all 2^k corners for near-parallel (1e-15 to 1e-6 rad),
duplicated, opposite, zero, coplanar and collinear generators.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _linalg
from .._linalg import RANK_RTOL
from .._records import build
from .._validation import check_matrix, check_vector
from ._generators import canonical_signs, column_norms, reduce_generators
from ._hyperplanes import hyperplane_vertices, hyperplanes
from ._polygon import zonogon, zonogon_vertices
from ._zonohedron import blocks, zonohedron, zonohedron_polygons
from ._zonotope import (
    MAX_DIM,
    Zonotope,
    cache_vertices,
    max_facet_count,
    membership_tolerance,
)

__all__ = ["ZonotopeBatch", "zonotope", "zonotope_batch"]


@dataclass
class ZonotopeBatch:
    """N zonotopes with packed facets, one row per zonotope (treat as read-only).

    Attributes
    ----------
    center : (N, m) ndarray
    generators : (N, m, k) ndarray
    normals : (N, F, m) ndarray
        ``normals[i, :facet_count[i]]`` are the facets of zonotope i, NaN after;
        ``F = max_facet_count(m, k)``.  The facets of a zonotope in generic
        position come in the order :func:`zonotope` gives them.
    offsets : (N, F) ndarray
        Zonotope i is ``{x : normals[i] @ x <= offsets[i]}`` (NaN rows ignored).
    facet_count : (N,) int ndarray
    rank : (N,) int ndarray
        Dimension of each zonotope (< m where flat).
    generic : (N,) bool ndarray
        Full rank and generators in generic position (none zero, no two
        parallel, in 3-D no three coplanar, in m-D no m - 1 dependent and no
        m in one hyperplane): ``facet_count(m, k)`` facets; for m <= 3 the
        closed forms of :mod:`dynmanip.zonotope` apply.
    tolerance : (N,) ndarray
        Absolute membership tolerance of each zonotope.
    vertices : list of (v_i, m) ndarray or None
        When built with ``vertices=True``.
    faces : list of list of (p,) int ndarray or None
        For m = 3 with ``vertices=True``: the facet polygons of each zonotope.
    edges : (N, m, k) ndarray or None
        The generators in the order of the facet construction: for m = 2
        oriented into the upper half-plane and sorted by angle (the boundary
        walk), for m = 3 canonically oriented, for m >= 4 as given; valid on
        ``generic`` rows.
    """

    center: NDArray[np.float64]
    generators: NDArray[np.float64]
    normals: NDArray[np.float64]
    offsets: NDArray[np.float64]
    facet_count: NDArray[np.int64]
    rank: NDArray[np.int64]
    generic: NDArray[np.bool_]
    tolerance: NDArray[np.float64]
    vertices: list | None = None
    faces: list | None = None
    edges: NDArray[np.float64] | None = None

    def __len__(self) -> int:
        return int(self.center.shape[0])

    @property
    def dim(self) -> int:
        """Ambient dimension m."""
        return int(self.center.shape[1])

    @property
    def proj(self) -> NDArray[np.float64] | None:
        """For m = 3: ``n_p . h_l`` per generator-pair plane, shape (N, P, k), on ``generic`` rows.

        Computed on each access from ``normals`` and ``edges`` (it is not
        stored: it has k^3 / 2 values per zonotope); None for m < 3.
        """
        if self.dim != 3 or self.edges is None:
            return None
        k = self.edges.shape[2]
        return self.normals[:, 0 : k * (k - 1) : 2] @ self.edges

    @classmethod
    def concatenate(cls, parts: list[ZonotopeBatch]) -> ZonotopeBatch:
        """The zonotopes of several batches (of the same m and k), in order."""
        if len(parts) == 1:
            return parts[0]

        def join(name):
            values = [getattr(p, name) for p in parts]
            if any(v is None for v in values):
                return None
            if isinstance(values[0], list):
                return [item for v in values for item in v]
            return np.concatenate(values)

        return cls(**{name: join(name) for name in cls.__dataclass_fields__})

    @classmethod
    def of(cls, z: Zonotope) -> ZonotopeBatch:
        """One zonotope as a batch of one (facets only, without the closed-form facet data)."""
        f = z.normals.shape[0]
        return cls(
            center=z.center[None],
            generators=z.generators[None],
            normals=z.normals[None],
            offsets=z.offsets[None],
            facet_count=np.array([f]),
            rank=np.array([z.rank]),
            generic=np.zeros(1, dtype=bool),
            tolerance=np.array([z.tolerance]),
        )

    def item(self, i: int, cls: type[Zonotope] = Zonotope) -> Zonotope:
        """Zonotope ``i`` as a :class:`Zonotope` (or subclass).

        Its vertices are those of this batch when it was built with
        ``vertices=True``, else enumerated when first asked for.
        """
        f = int(self.facet_count[i])
        z = build(
            cls,
            center=self.center[i],
            generators=self.generators[i],
            normals=self.normals[i, :f],
            offsets=self.offsets[i, :f],
            rank=int(self.rank[i]),
        )
        if self.vertices is not None:
            cache_vertices(z, self.vertices[i], [] if self.faces is None else self.faces[i])
        return z


def zonotope(generators: ArrayLike, center: ArrayLike | None = None) -> Zonotope:
    """Compute the vertices and facets of ``{center + G s : |s|_inf <= 1}``.

    Parameters
    ----------
    generators : (m, k) array_like
        Generator matrix G, with m in 1..6 (:data:`MAX_DIM`) and any k >= 0.
    center : (m,) array_like, optional
        Centre c; zero by default.

    Returns
    -------
    Zonotope
        For m <= 3 with its vertices; for m >= 4 they are enumerated when
        first asked for (``z.vertices``), as their number grows as ``k^(m - 1)``.

    Examples
    --------
    The unit square:

    >>> z = zonotope([[1.0, 0.0], [0.0, 1.0]])
    >>> z.vertices.tolist()
    [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]
    >>> z.offsets.tolist()
    [1.0, 1.0, 1.0, 1.0]
    """
    G = check_matrix("generators", generators)
    m = G.shape[0]
    if not 1 <= m <= MAX_DIM:
        raise ValueError(f"generators must have 1 to {MAX_DIM} rows (task dimension), got {m}")
    c = np.zeros(m) if center is None else check_vector("center", center, m)
    return zonotope_batch(G[None], c[None], vertices=m <= 3).item(0)


def zonotope_batch(
    G: NDArray[np.float64],
    center: NDArray[np.float64],
    *,
    vertices: bool = False,
    svd=None,
    norms: NDArray[np.float64] | None = None,
) -> ZonotopeBatch:
    """The zonotopes ``{center[i] + G[i] s : |s|_inf <= 1}`` of a stack, on validated arrays.

    Parameters
    ----------
    G : (N, m, k) ndarray
        Finite generators, m >= 1 (the public functions allow up to :data:`MAX_DIM`).
    center : (N, m) ndarray
    vertices : bool, default False
        Also enumerate the vertices (and, in 3-D, the facet polygons).
    svd : tuple, optional
        ``(U, s)`` of ``G`` (``U (N, m, m)``, ``s (N, min(m, k))``) when the
        caller has it already.
    norms : (N, k) ndarray, optional
        Column norms of ``G``.

    Returns
    -------
    ZonotopeBatch
    """
    N, m, k = G.shape
    if norms is None:
        norms = column_norms(G)
    scale = np.maximum.reduce(norms, axis=1) if k else np.zeros(N)
    tol = RANK_RTOL * scale
    if svd is None:
        U, s = _linalg.left_singular(G)  # (N, m, m), (N, min(m, k)); empty stacks too
    else:
        U, s = svd[0], svd[1]
    F = max_facet_count(m, k)
    # Full rank: the m-th singular value is not zero to RANK_RTOL (see numerical_rank).
    full = s[:, m - 1] > RANK_RTOL * s[:, 0] if k >= m else np.zeros(N, dtype=bool)
    built = None
    if N and np.logical_and.reduce(full):
        built = _full_rank(G, norms, tol, vertices)
        if built.offsets.shape[1] == F and np.logical_and.reduce(built.generic):  # the common case
            count, rank = np.empty(N, dtype=np.int64), np.empty(N, dtype=np.int64)
            count.fill(F)
            rank.fill(m)
            return _assemble(
                G, center, scale, rank, built.normals, built.offsets, count, built, vertices
            )
    rank = _linalg.numerical_rank(s) * (scale > 0.0)
    out = _Packed(N, m, F, vertices)
    generic = np.zeros(N, dtype=bool)
    rows = np.flatnonzero(full)
    if rows.size:
        built = (
            built if built is not None else _full_rank(G[rows], norms[rows], tol[rows], vertices)
        )
        fast = ~built.reducible & ~built.flat
        generic[rows] = built.generic
        out.put(rows[fast], built, fast)
        for i in rows[~fast]:
            H = reduce_generators(G[i], tol[i])
            if H.shape[1] >= m:
                one = _full_rank(H[None], column_norms(H)[None], tol[i : i + 1], vertices, True)
                if not one.flat[0]:
                    out.put([i], one)
                    continue
            # Fewer than m generators after merging, or all of them in one plane within
            # ANGLE_TOL (full rank by the SVD, but only just): a flat zonotope.
            Uh, rank_h = _basis_and_rank(H)
            rank[i] = min(rank_h, m - 1)
            out.put_flat(i, H, Uh, int(rank[i]), vertices)
        for i in rows[~fast]:
            out.support(i, G[i])
    for i in np.flatnonzero(~full):
        out.put_flat(i, G[i], U[i], int(rank[i]), vertices)
        out.support(i, G[i])
    # The closed-form data of the full-rank rows (NaN elsewhere; used where ``generic``).
    edges = _spread(N, rows, built.edges if rows.size else np.zeros((0, m, k)))
    closed = _Built(None, None, generic, None, edges)
    return _assemble(
        G, center, scale, rank, out.normals, out.offsets, out.count, closed, vertices, out
    )


def _assemble(G, center, scale, rank, normals, offsets, count, built, vertices, packed=None):
    """The ZonotopeBatch from facets about the origin (and the closed-form data in ``built``)."""
    m = G.shape[1]
    offsets = offsets + (normals @ center[:, :, None])[:, :, 0]
    verts = faces = None
    if vertices:
        source = packed if packed is not None else built
        verts = [v + c for v, c in zip(source.vertices, center)]
        faces = source.faces if m == 3 else None
    return ZonotopeBatch(
        center=center,
        generators=G,
        normals=normals,
        offsets=offsets,
        facet_count=count,
        rank=rank,
        generic=built.generic,
        tolerance=membership_tolerance(scale, center),
        vertices=verts,
        faces=faces,
        edges=built.edges,
    )


def _basis_and_rank(H: NDArray[np.float64]) -> tuple[NDArray[np.float64], int]:
    """Left singular vectors (m, m) and numerical rank of one generator matrix ``H (m, p)``."""
    m, p = H.shape
    if p == 0:
        return np.eye(m), 0
    U, s = _linalg.svd(H[None])[:2]
    return U[0], int(_linalg.numerical_rank(s)[0])


def _spread(N: int, rows, values):
    """``values`` of ``rows`` placed in an (N, ...) array, NaN elsewhere."""
    out = np.full((N,) + values.shape[1:], np.nan)
    out[rows] = values
    return out


class _Built(NamedTuple):
    """Facets (about the origin) of a stack of full-rank zonotopes."""

    normals: NDArray[np.float64]
    offsets: NDArray[np.float64]
    generic: NDArray[np.bool_]
    reducible: NDArray[np.bool_]
    edges: NDArray[np.float64]
    vertices: list | None = None
    faces: list | None = None
    flat: NDArray[np.bool_] | None = None
    """In 3-D, rows whose generators all lie in one plane within ``ANGLE_TOL``."""


def _full_rank(H, norms, tol, vertices: bool, reduced: bool = False) -> _Built:
    """Facets (and vertices) of full-rank zonotopes; rows with zero or parallel generators
    are flagged ``reducible`` (and get no vertices) unless ``reduced`` says there are none,
    and rows with all generators in one plane are flagged ``flat`` (no vertices either)."""
    N, m, k = H.shape
    no = np.zeros(N, dtype=bool)
    if m == 1:  # a sum of absolute values: zero and parallel generators need no care
        h = np.add.reduce(abs(H[:, 0, :]), axis=1)
        normals = np.empty((N, 2, 1))
        normals[:, 0], normals[:, 1] = -1.0, 1.0
        verts = [np.array([[-v], [v]]) for v in h] if vertices else None
        ok = np.ones(N, dtype=bool)
        return _Built(normals, np.stack([h, h], axis=1), ok, ~ok, H, vertices=verts, flat=no)
    if m == 2:
        z = zonogon(H, norms, tol)
        ok = np.ones(N, dtype=bool) if reduced else ~z.reducible
        verts = list(zonogon_vertices(z)) if vertices else None
        return _Built(z.normals, z.offsets, ok, ~ok, z.edges, vertices=verts, flat=no)
    if m >= 4:
        h = hyperplanes(H, norms, tol, reduced=reduced)
        verts = None
        if vertices:
            verts = [None] * N
            for i in np.flatnonzero(~h.reducible & ~h.flat):
                verts[i] = hyperplane_vertices(h, i, float(tol[i]))
        return _Built(h.normals, h.offsets, h.generic, h.reducible, H, verts, None, h.flat)
    units = H / (norms + (norms == 0.0))[:, None, :]  # zero generators: reducible
    sign = canonical_signs(units)
    z = zonohedron(H * sign, units * sign, norms, tol, reduced=reduced)
    verts = faces = None
    if vertices:
        verts, faces = [None] * N, [[] for _ in range(N)]
        for i in np.flatnonzero(~z.reducible & ~z.flat):
            verts[i], faces[i] = zonohedron_polygons(z, i, float(tol[i]))
    return _Built(z.normals, z.offsets, z.generic, z.reducible, z.generators, verts, faces, z.flat)


class _Packed:
    """The output arrays of :func:`zonotope_batch`, filled row by row."""

    def __init__(self, N: int, m: int, F: int, vertices: bool) -> None:
        self.normals = np.full((N, F, m), np.nan)
        self.offsets = np.full((N, F), np.nan)  # about the origin until the end
        self.count = np.zeros(N, dtype=np.int64)
        self.vertices = [None] * N if vertices else None
        self.faces = [[] for _ in range(N)] if vertices else None

    def put(self, rows, built: _Built, which=None) -> None:
        """Rows ``rows`` from the rows ``which`` (default all) of ``built``."""
        rows = np.asarray(rows)
        which = np.arange(rows.size) if which is None else np.flatnonzero(which)
        normals, offsets = built.normals[which], built.offsets[which]
        valid = ~np.isnan(offsets)
        if valid.all():
            f = offsets.shape[1]
            self.normals[rows, :f] = normals
            self.offsets[rows, :f] = offsets
            self.count[rows] = f
        else:  # planes merged away: pack the remaining facets to the front, in order
            order = np.argsort(~valid, axis=1, kind="stable")
            f = offsets.shape[1]
            self.normals[rows, :f] = np.take_along_axis(normals, order[:, :, None], axis=1)
            self.offsets[rows, :f] = np.take_along_axis(offsets, order, axis=1)
            self.count[rows] = np.add.reduce(valid, axis=1)
        if self.vertices is not None:
            for row, r in zip(rows, which):
                self.vertices[row] = built.vertices[r]
                if built.faces is not None:
                    self.faces[row] = built.faces[r]

    def support(self, i: int, G: NDArray[np.float64]) -> None:
        """Offsets of row ``i``: the support function of the generators ``G (m, k)`` as given.

        For the rows built from merged or dropped generators, or flattened:
        each facet then supports the zonotope itself, and the pairs of a flat
        one get its half-thickness (0 for exactly flat generators).
        """
        f = int(self.count[i])
        for _, rows in blocks(1, f, G.shape[1]):
            proj = self.normals[i, rows] @ G
            self.offsets[i, rows] = np.add.reduce(abs(proj), axis=1)

    def put_flat(self, i: int, G, U, rank: int, vertices: bool) -> None:
        """A flat zonotope: built in its affine hull, plus equality pairs for the rest."""
        m = G.shape[0]
        if rank == 0:  # no direction is spanned, whatever U says (it may be empty)
            U = np.eye(m)
        basis, w = U[:, :rank], U[:, rank:].T
        if rank == 0:
            normals_l, offsets_l, verts_l = np.zeros((0, m)), np.zeros(0), np.zeros((1, m))
        else:
            sub = zonotope_batch((basis.T @ G)[None], np.zeros((1, rank)), vertices=vertices)
            f = int(sub.facet_count[0])
            normals_l = sub.normals[0, :f] @ basis.T
            offsets_l = sub.offsets[0, :f]
            verts_l = sub.vertices[0] @ basis.T if vertices else None
        normals = np.vstack([normals_l, w, -w])
        f = normals.shape[0]
        self.normals[i, :f] = normals
        self.offsets[i, :f] = np.concatenate([offsets_l, np.zeros(2 * w.shape[0])])
        self.count[i] = f
        if vertices:
            self.vertices[i] = verts_l
