"""Exact zonotope geometry in 1, 2 and 3 dimensions, from the generators.

A zonotope is the image of the unit box under an affine map,

.. math:: Z = \\{ c + G s : \\|s\\|_\\infty \\le 1 \\},

with centre ``c`` (m,) and generator matrix ``G`` (m, k).  The acceleration
polytope of Eq. (12) is the zonotope with ``G = J M^-1 L`` and
``c = x_bias``.  Its vertices and facets follow from the generators directly
(no linear program, no generic convex hull):

* in 2-D each distinct generator direction contributes the two edges +-2h,
  and walking them in order of angle gives the vertices counter-clockwise;
* in 3-D each plane spanned by two generator directions contributes the two
  facets +-n, and each facet is itself a 2-D zonotope of the generators that
  lie in its plane.

Degenerate cases are normal cases here.  Zero generators are dropped and
parallel generators are merged (their sum is one generator of the same set).
When the generators span fewer than ``m`` dimensions (a rank-deficient
J M^-1 L, e.g. at a singularity) the zonotope is *flat*: it is computed in
its affine hull and the directions normal to that hull appear as pairs of
facets ``w . x <= w . c`` and ``-w . x <= -w . c`` -- an equality written as
two inequalities -- so that ``normals @ x <= offsets`` still describes the set
exactly.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import check_matrix, check_vector

__all__ = ["Zonotope", "zonotope", "RANK_RTOL", "ANGLE_TOL"]

RANK_RTOL = 1e-9
"""Relative tolerance below which a singular value counts as zero."""

ANGLE_TOL = 1e-9
"""Angle in radians below which two generators count as parallel (or a generator
as lying in a facet plane).  Merging them moves vertices by at most about
``ANGLE_TOL`` times the generator length."""


@dataclass(frozen=True)
class Zonotope:
    """A zonotope with its vertices and facets.

    Attributes
    ----------
    center : (m,) ndarray
        Centre of symmetry, which is also the centroid.
    generators : (m, k) ndarray
        Generators as given (zero and parallel ones included).
    vertices : (v, m) ndarray
        Vertices; counter-clockwise for m = 2 (and for a flat polygon, in the
        orientation of its plane basis).
    normals : (f, m) ndarray
        Unit outward facet normals.
    offsets : (f,) ndarray
        Facet offsets: the zonotope is ``{x : normals @ x <= offsets}``.
    rank : int
        Dimension of the affine hull (``rank < m`` means flat).
    faces : list of (p,) int ndarray
        For m = 3, the vertex indices of each facet polygon, ordered
        counter-clockwise seen from outside, one per row of ``normals``
        (empty list for m = 2 and for flat zonotopes, whose "facets" are
        bounding inequalities rather than polygons).
    """

    center: NDArray[np.float64]
    generators: NDArray[np.float64]
    vertices: NDArray[np.float64]
    normals: NDArray[np.float64]
    offsets: NDArray[np.float64]
    rank: int
    faces: list = field(default_factory=list)

    @property
    def dim(self) -> int:
        """Ambient dimension m."""
        return int(self.center.shape[0])

    @property
    def centroid(self) -> NDArray[np.float64]:
        """Centroid, equal to the centre for a centrally symmetric set, shape (m,)."""
        return self.center

    @property
    def is_flat(self) -> bool:
        """True when the zonotope has no interior (rank < m)."""
        return self.rank < self.dim

    @property
    def tolerance(self) -> float:
        """Absolute tolerance used for membership tests, scaled to the generators."""
        return RANK_RTOL * max(1.0, _scale(self.generators), float(np.abs(self.center).max()))

    def contains(self, x: ArrayLike, *, atol: float | None = None) -> bool:
        """Whether the point ``x`` (m,) lies in the zonotope (boundary included)."""
        x = check_vector("x", x, self.dim)
        tol = self.tolerance if atol is None else atol
        return bool(np.all(self.normals @ x <= self.offsets + tol))

    def support(self, direction: ArrayLike) -> float:
        """Support function max over the zonotope of ``direction . x``."""
        d = check_vector("direction", direction, self.dim)
        return float(d @ self.center + np.abs(d @ self.generators).sum())


def _scale(generators: NDArray[np.float64]) -> float:
    if generators.size == 0:
        return 0.0
    return float(np.linalg.norm(generators, axis=0).max())


def zonotope(generators: ArrayLike, center: ArrayLike | None = None) -> Zonotope:
    """Compute the vertices and facets of ``{center + G s : |s|_inf <= 1}``.

    Parameters
    ----------
    generators : (m, k) array_like
        Generator matrix G, with m in {1, 2, 3} and any k >= 0.
    center : (m,) array_like, optional
        Centre c; zero by default.

    Returns
    -------
    Zonotope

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
    if m not in (1, 2, 3):
        raise ValueError(f"generators must have 1, 2 or 3 rows (task dimension), got {m}")
    c = np.zeros(m) if center is None else check_vector("center", center, m)
    return _zonotope(G, c)


def _zonotope(
    G: NDArray[np.float64],
    c: NDArray[np.float64],
    *,
    with_vertices: bool = True,
    svd=None,
    norms: NDArray[np.float64] | None = None,
    cls: type[Zonotope] = Zonotope,
) -> Zonotope:
    """:func:`zonotope` on validated input.

    Without vertices (an empty (0, m) array, no faces) when only the facets
    are wanted, as in dynmanip.batch; ``svd`` may pass ``np.linalg.svd(G)``
    (only its ``U`` and ``s`` are used) and ``norms`` the column norms of G
    when the caller has computed them already; ``cls`` is the class of the
    result (a subclass of :class:`Zonotope` with the same fields).
    """
    m = G.shape[0]
    if norms is None:
        norms = _column_norms(G)  # = np.linalg.norm(G, axis=0), bit for bit
    scale = float(norms.max()) if norms.size else 0.0  # = _scale(G)
    tol = RANK_RTOL * scale
    if scale == 0.0:
        rank = 0
    else:
        U, s, _ = np.linalg.svd(G) if svd is None else svd
        sv = s.tolist()
        threshold = RANK_RTOL * sv[0]
        rank = sum(v > threshold for v in sv)

    if rank == m:  # basis = I: the products with it below would change nothing
        verts_l, normals, offsets_l, faces = _full_rank(G, tol, with_vertices, norms)
        vertices = c + verts_l if with_vertices else np.zeros((0, m))
        offsets = offsets_l + normals @ c
    else:
        if rank == 0:
            basis, complement = np.zeros((m, 0)), np.eye(m)
        else:
            basis, complement = U[:, :rank], U[:, rank:]
        verts_l, normals_l, offsets_l, faces = _full_rank(basis.T @ G, tol, with_vertices)
        vertices = c + verts_l @ basis.T if with_vertices else np.zeros((0, m))
        normals = normals_l @ basis.T
        offsets = offsets_l + normals @ c
        w = complement.T
        normals = np.vstack([normals, w, -w])
        offsets = np.concatenate([offsets, w @ c, -(w @ c)])
        faces = []
    return cls(
        center=c,
        generators=G,
        vertices=vertices,
        normals=normals,
        offsets=offsets,
        rank=rank,
        faces=faces,
    )


def _full_rank(G: NDArray[np.float64], tol: float, with_vertices: bool = True, norms=None):
    """Vertices, normals, offsets (about the origin) and faces of a full-rank zonotope.

    Without vertices, the 3-D case skips the facet polygons (vertices and
    faces come back empty); 1-D and 2-D cost nothing extra and are returned
    whole.  ``norms`` may pass the column norms of G.
    """
    r = G.shape[0]
    if r == 0:
        return np.zeros((1, 0)), np.zeros((0, 0)), np.zeros(0), []
    if r == 1:
        h = float(np.abs(G).sum())
        return np.array([[-h], [h]]), np.array([[-1.0], [1.0]]), np.array([h, h]), []
    if r == 2:
        fast = _polygon_generic(G, tol, norms)
        verts, normals, offsets = fast if fast is not None else _polygon(G, tol)
        return verts, normals, offsets, []
    if not with_vertices:
        return _zonohedron(G, tol, with_vertices=False)
    fast = _zonohedron_generic(G, tol, norms)
    return fast if fast is not None else _zonohedron(G, tol)


def _merge_parallel(G: NDArray[np.float64], tol: float) -> NDArray[np.float64]:
    """Drop zero generators and sum parallel ones; returns (r, p) distinct directions.

    Each column is oriented canonically (first clearly non-zero component
    positive) before merging, which does not change the zonotope because
    ``s`` ranges over a symmetric box.
    """
    norms = np.linalg.norm(G, axis=0)
    G = G[:, norms > tol]
    if G.shape[1] == 0:
        return G
    units = G / np.linalg.norm(G, axis=0)
    for j in range(G.shape[1]):
        lead = np.flatnonzero(np.abs(units[:, j]) > RANK_RTOL)[0]
        if units[lead, j] < 0:
            G[:, j] *= -1
            units[:, j] *= -1
    merged: list[NDArray[np.float64]] = []
    merged_units: list[NDArray[np.float64]] = []
    for j in range(G.shape[1]):
        for idx, u in enumerate(merged_units):
            if np.linalg.norm(u - units[:, j]) < ANGLE_TOL:
                merged[idx] = merged[idx] + G[:, j]
                break
        else:
            merged.append(G[:, j].copy())
            merged_units.append(units[:, j])
    return np.array(merged).T


def _polygon(G: NDArray[np.float64], tol: float):
    """Counter-clockwise vertices and edge facets of a full-rank 2-D zonotope."""
    H = _merge_parallel(G, tol)
    # Orient every generator into the upper half-plane, then sort by angle:
    # walking +2h in that order and then -2h traces the boundary CCW.
    flip = (H[1] < -tol) | ((np.abs(H[1]) <= tol) & (H[0] < 0))
    H = np.where(flip, -H, H)
    H = H[:, np.argsort(np.arctan2(H[1], H[0]))]
    edges = np.hstack([2 * H, -2 * H])
    start = -H.sum(axis=1)
    verts = start + np.vstack([np.zeros(2), np.cumsum(edges.T, axis=0)[:-1]])
    direc = edges / np.linalg.norm(edges, axis=0)
    normals = np.column_stack([direc[1], -direc[0]])  # edge direction turned -90 deg
    offsets = np.abs(normals @ H).sum(axis=1)
    return verts, normals, offsets


def _zonohedron(G: NDArray[np.float64], tol: float, *, with_vertices: bool = True):
    """Vertices, facets and facet polygons of a full-rank 3-D zonotope."""
    H = _merge_parallel(G, tol)
    units = H / np.linalg.norm(H, axis=0)
    p = H.shape[1]
    # Planes of all generator pairs (in pair order), then the first of each
    # group of parallel ones -- a greedy pass over the precomputed "parallel" table.
    ii, jj = _pairs(p)
    pair_normals = np.cross(units[:, ii].T, units[:, jj].T)
    pair_normals /= np.linalg.norm(pair_normals, axis=1)[:, None]  # distinct, so never zero
    parallel = (
        np.linalg.norm(np.cross(pair_normals[:, None, :], pair_normals[None, :, :]), axis=2)
        < ANGLE_TOL
    ).tolist()
    kept: list[int] = []
    for a in range(ii.size):
        if not any(parallel[a][b] for b in kept):
            kept.append(a)
    plane_normals = list(pair_normals[kept])

    normals: list[NDArray[np.float64]] = []
    offsets: list[float] = []
    face_points: list[NDArray[np.float64]] = []
    if not with_vertices:
        nrm = np.array(plane_normals)
        proj = nrm @ H
        in_plane = np.abs(proj) <= ANGLE_TOL * np.linalg.norm(H, axis=0)
        off = np.where(in_plane, 0.0, np.abs(proj)).sum(axis=1)
        normals_pm = np.stack([nrm, -nrm], axis=1).reshape(-1, 3)
        return np.zeros((0, 3)), normals_pm, np.repeat(off, 2), []
    for nrm in plane_normals:
        proj = nrm @ H
        in_plane = np.abs(proj) <= ANGLE_TOL * np.linalg.norm(H, axis=0)
        shift = (np.sign(proj) * ~in_plane) @ H.T
        e1 = units[:, np.flatnonzero(in_plane)[0]]
        e2 = np.cross(nrm, e1)  # (e1, e2, nrm) right-handed: CCW seen from +nrm
        basis = np.column_stack([e1, e2])
        poly, _, _ = _polygon(basis.T @ H[:, in_plane], tol)
        poly3 = poly @ basis.T
        for sign in (1.0, -1.0):
            normals.append(sign * nrm)
            offsets.append(float(np.abs(proj[~in_plane]).sum()))
            # The -nrm face is the mirror image; reverse to stay CCW from outside.
            pts = shift + poly3 if sign > 0 else -shift - poly3[::-1]
            face_points.append(pts)

    merge_tol = max(tol, 1e-12) * 10
    merged = _merge_points(face_points, merge_tol)
    if merged is not None:
        return merged[0], np.array(normals), np.array(offsets), merged[1]
    vertices: list[NDArray[np.float64]] = []
    faces: list[NDArray[np.int64]] = []
    for pts in face_points:
        idx = []
        for pt in pts:
            for k, v in enumerate(vertices):
                if np.abs(v - pt).max() <= merge_tol:
                    idx.append(k)
                    break
            else:
                vertices.append(pt)
                idx.append(len(vertices) - 1)
        faces.append(np.array(idx, dtype=np.int64))
    return np.array(vertices), np.array(normals), np.array(offsets), faces


def _merge_points(face_points: list[NDArray[np.float64]], merge_tol: float):
    """Merge the facets' corner points into vertices without a Python loop per point.

    The loop in :func:`_zonohedron` gives each point the first earlier vertex
    within ``merge_tol`` (max-norm), else makes it a new vertex.  With ``f(i)``
    the first point close to point i, that loop's answer is "point i belongs
    to vertex f(i)" whenever ``f(f(i)) == f(i)`` for every i (each first
    neighbour is itself a vertex) -- checked here; None when it fails, and the
    caller runs the loop.
    """
    pts = np.concatenate(face_points)
    close = np.abs(pts[:, None, :] - pts[None, :, :]).max(axis=2) <= merge_tol
    first = np.argmax(close, axis=1)
    if not np.array_equal(first[first], first):
        return None
    reps = np.flatnonzero(first == np.arange(first.size))
    number = np.empty(first.size, dtype=np.int64)
    number[reps] = np.arange(reps.size)
    owner = number[first]
    bounds = np.cumsum([0] + [len(f) for f in face_points])
    faces = [owner[a:b].copy() for a, b in zip(bounds[:-1], bounds[1:])]
    return pts[reps], faces


# ---------------------------------------------------------------------------
# Generic position, vectorized over a stack of states
# ---------------------------------------------------------------------------
#
# Almost every state of a real arm puts the generators of its polytope in
# *generic position*: none is zero, no two are parallel and (in 3-D) no three
# are coplanar.  Then a 2-D zonotope of k generators has exactly 2k edges and
# a 3-D one exactly k(k-1) facets, one pair per pair of generators, and the
# facets follow from array operations alone.  The functions below compute
# them for a stack of N generator matrices at once -- the same facets, in the
# same order, as :func:`_polygon` and :func:`_zonohedron` -- and flag the
# states that are *not* generic, which the callers send through the general
# (looping) code above.  :func:`zonotope` uses them with N = 1 and
# :mod:`dynmanip.batch` with N in the thousands.


@dataclass(frozen=True)
class GenericFacets:
    """Facets of a stack of full-rank zonotopes in generic position (about the origin).

    Attributes
    ----------
    ok : (N,) bool ndarray
        True where the state is in generic position; the other rows of the
        arrays below are meaningless and must be recomputed by :func:`zonotope`.
    normals : (N, F, m) ndarray
        Unit outward normals, F = 2 (m = 1), 2k (m = 2) or k(k-1) (m = 3).
    offsets : (N, F) ndarray
        Offsets of the zonotope centred at the origin: ``normals @ x <= offsets``.
    generators : (N, m, k) ndarray
        The generators as oriented by the construction (2-D: into the upper
        half-plane and sorted by angle; 3-D: first clear component positive).
    proj : (N, P, k) ndarray or None
        3-D only: ``n_p . h_j`` for each generator-pair plane p (P = k(k-1)/2,
        pairs in ``numpy.triu_indices`` order).
    in_plane : (N, P, k) bool ndarray or None
        3-D only: which generators lie in plane p (exactly its own pair when ok).
    """

    ok: NDArray[np.bool_]
    normals: NDArray[np.float64]
    offsets: NDArray[np.float64]
    generators: NDArray[np.float64]
    proj: NDArray[np.float64] | None = None
    in_plane: NDArray[np.bool_] | None = None


def facet_count(m: int, k: int) -> int:
    """Number of facets of an m-D zonotope of k generators in generic position."""
    return {1: 2, 2: 2 * k, 3: k * (k - 1)}[m]


def max_facet_count(m: int, k: int) -> int:
    """The most facets :func:`zonotope` can return for k generators in m dimensions.

    Degenerate (merged, dropped or flat) cases never exceed this: a flat
    zonotope adds one pair of equality facets per missing dimension.
    """
    if m == 1:
        return 2
    if m == 2:
        return max(2 * k, 4)
    return max(k * (k - 1), 2 * k + 2, 6)


# cos(angle) above which two unit vectors are *possibly* parallel.  The exact
# tests of the looping code (|u - v| < ANGLE_TOL, |n x n'| < ANGLE_TOL) only
# pass far above this (cos > 1 - 1e-18), so a state that passes this cheaper
# test is certainly not merged by them; one that fails it goes to them.
_PARALLEL_COS = 1.0 - 1e-12


@functools.lru_cache(maxsize=64)
def _pairs(k: int) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    ii, jj = np.triu_indices(k, 1)
    ii.setflags(write=False)
    jj.setflags(write=False)
    return ii, jj


def _column_norms(G: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.sqrt(np.sum(G * G, axis=-2))


def _parallel_pairs(vectors: NDArray[np.float64], exact) -> NDArray[np.bool_]:
    """Per state, whether two of the (N, d, k) unit vectors count as parallel.

    A cheap Gram test picks the candidate pairs; ``exact(a, b)`` -- the test
    of the looping code, on (c, d) arrays of candidate pairs -- decides them.
    """
    N, _, k = vectors.shape
    if k < 2:
        return np.zeros(N, bool)
    ii, jj = _pairs(k)
    gram = np.swapaxes(vectors, 1, 2) @ vectors
    rows, pairs = np.nonzero(np.abs(gram[:, ii, jj]) > _PARALLEL_COS)
    found = np.zeros(N, bool)
    if rows.size:
        a, b = vectors[rows, :, ii[pairs]], vectors[rows, :, jj[pairs]]
        found[rows[exact(a, b)]] = True
    return found


def _same_direction(a, b):  # _merge_parallel: |u - v| < ANGLE_TOL
    return np.sqrt(np.sum((a - b) ** 2, axis=1)) < ANGLE_TOL


def _canonical_sign(units: NDArray[np.float64]) -> NDArray[np.float64]:
    """_merge_parallel's orientation: first clearly non-zero component positive, (N, 1, k)."""
    first = units[:, -1]
    for row in range(units.shape[1] - 2, -1, -1):
        u = units[:, row]
        first = np.where(np.abs(u) > RANK_RTOL, u, first)
    return np.where(first < 0, -1.0, 1.0)[:, None, :]


def generic_facets(G: NDArray[np.float64], tol: NDArray[np.float64]) -> GenericFacets:
    """Facets of the zonotopes ``{G[i] s : |s|_inf <= 1}`` for a stack of full-rank G.

    Parameters
    ----------
    G : (N, m, k) ndarray
        Generator matrices, m in {1, 2, 3}; each assumed of rank m (callers
        check the rank: a rank-deficient state that passes the generic-position
        tests below is not flagged).
    tol : (N,) ndarray
        Absolute tolerance per state, ``RANK_RTOL`` times the largest
        generator norm, as in :func:`zonotope`.

    Returns
    -------
    GenericFacets
    """
    with np.errstate(divide="ignore", invalid="ignore"):  # degenerate rows are flagged
        return _generic_facets(G, tol)


def _generic_facets(G, tol) -> GenericFacets:
    N, m, k = G.shape
    if m == 1:
        h = np.abs(G[:, 0, :]).sum(axis=1)
        normals = np.broadcast_to(np.array([[-1.0], [1.0]]), (N, 2, 1)).copy()
        return GenericFacets(np.ones(N, bool), normals, np.stack([h, h], axis=1), G)
    norms = _column_norms(G)
    ok = np.all(norms > tol[:, None], axis=1)
    units = G / np.where(norms > 0, norms, 1.0)[:, None, :]
    sign = _canonical_sign(units)
    units = units * sign
    ok &= ~_parallel_pairs(units, _same_direction)
    if m == 2:
        return _polygon_facets(G, tol, ok)
    return _zonohedron_facets(G * sign, units, norms, tol, ok)


def _polygon_facets(H, tol, ok) -> GenericFacets:
    N, _, k = H.shape
    y, x = H[:, 1, :], H[:, 0, :]
    t = tol[:, None]
    # _polygon's orientation into the upper half-plane, then its sort by angle.
    flip = (y < -t) | ((np.abs(y) <= t) & (x < 0))
    H = np.where(flip[:, None, :], -H, H)
    order = np.argsort(np.arctan2(H[:, 1, :], H[:, 0, :]), axis=1)
    H = H[np.arange(N)[:, None, None], np.arange(2)[None, :, None], order[:, None, :]]
    edges = 2 * H
    direc = edges / _column_norms(edges)[:, None, :]
    normals = np.empty((N, 2 * k, 2))
    normals[:, :k, 0] = direc[:, 1, :]  # edge direction turned -90 deg
    normals[:, :k, 1] = -direc[:, 0, :]
    normals[:, k:] = -normals[:, :k]  # the edges -2h, walked second
    offsets = np.abs(normals[:, :k] @ H).sum(axis=2)
    return GenericFacets(ok, normals, np.concatenate([offsets, offsets], axis=1), H)


def _zonohedron_facets(H, units, norms, tol, ok) -> GenericFacets:
    """3-D facets; H and units already in the canonical orientation."""
    N, _, k = H.shape
    ii, jj = _pairs(k)
    P = ii.size
    if P == 0:  # one generator cannot span 3-D: never full rank
        return GenericFacets(np.zeros(N, bool), np.zeros((N, 0, 3)), np.zeros((N, 0)), H)
    a, b = units[:, :, ii], units[:, :, jj]
    a0, a1, a2 = a[:, 0], a[:, 1], a[:, 2]
    b0, b1, b2 = b[:, 0], b[:, 1], b[:, 2]
    c = np.empty((N, 3, P))  # the arithmetic of np.cross
    c[:, 0] = a1 * b2 - a2 * b1
    c[:, 1] = a2 * b0 - a0 * b2
    c[:, 2] = a0 * b1 - a1 * b0
    sin = _column_norms(c)
    # Each facet polygon is _polygon of the plane's two generators in the basis
    # (u_i, n x u_i); h_j must sit clearly above its first axis there.
    ok &= np.all(sin * norms[:, jj] > 2 * tol[:, None], axis=1)
    nrm = np.swapaxes(c / sin[:, None, :], 1, 2)  # (N, P, 3) unit plane normals
    proj = nrm @ H  # (N, P, k)
    aproj, limit = np.abs(proj), ANGLE_TOL * norms[:, None, :]
    in_plane = aproj <= limit
    # _zonohedron merges planes that are parallel within ANGLE_TOL.  Two such
    # planes put a third generator within about ANGLE_TOL of one of them
    # (|n . u| <= |n - n'| for u in the other plane), so testing every plane
    # for a third generator within 2 ANGLE_TOL flags every state it would merge.
    ok &= np.all(np.count_nonzero(aproj <= 2 * limit, axis=2) == 2, axis=1)
    off = np.where(in_plane, 0.0, aproj).sum(axis=2)
    normals = np.empty((N, P, 2, 3))
    normals[:, :, 0] = nrm
    normals[:, :, 1] = -nrm
    return GenericFacets(
        ok, normals.reshape(N, 2 * P, 3), np.repeat(off, 2, axis=1), H, proj, in_plane
    )


def _unit_columns(G: NDArray[np.float64], tol: float, norms=None):
    """Norms, canonically oriented unit columns and the orientation signs of a (m, k) G;
    None when a column is zero or two are parallel (the cases _merge_parallel changes)."""
    if norms is None:
        norms = _column_norms(G)
    if norms.min() <= tol:
        return None
    units = G / norms
    k = G.shape[1]
    ar = _arange(k)
    lead = (np.abs(units) > RANK_RTOL).argmax(axis=0)  # first clearly non-zero component
    sign = np.copysign(1.0, units[lead, ar])
    units *= sign
    if _has_parallel_pair(units, k):
        return None
    return norms, units, sign


def _has_parallel_pair(units: NDArray[np.float64], k: int) -> bool:
    """Whether two of the (m, k) canonically oriented unit columns count as parallel."""
    if k < 2:
        return False
    cos = np.abs((units.T @ units).take(_pair_flat(k)))  # |cos| of each pair, triu order
    if cos.max() <= _PARALLEL_COS:
        return False
    ii, jj = _pairs(k)
    cand = cos > _PARALLEL_COS
    return bool(_same_direction(units[:, ii[cand]].T, units[:, jj[cand]].T).any())


@functools.lru_cache(maxsize=64)
def _arange(k: int) -> NDArray[np.intp]:
    ar = np.arange(k)
    ar.setflags(write=False)
    return ar


@functools.lru_cache(maxsize=64)
def _pair_flat(k: int) -> NDArray[np.intp]:
    """Flat indices of the pairs (i < j) into a (k, k) array, numpy.triu_indices order."""
    ii, jj = _pairs(k)
    flat = ii * k + jj
    flat.setflags(write=False)
    return flat


def _polygon_generic(G: NDArray[np.float64], tol: float, norms=None):
    """:func:`_polygon` for a generic (2, k) G without loops; None if not generic.

    One state of :func:`generic_facets` written for a single matrix (fewer
    numpy calls), plus the vertices.
    """
    if norms is None:
        norms = _column_norms(G)
    if norms.min() <= tol:
        return None
    k = G.shape[1]
    # Parallel columns are parallel whatever their orientation: orient them
    # canonically (as _unit_columns does) only when the cheap test is inconclusive.
    if k > 1:
        units = G / norms
        cos = np.abs((units.T @ units).take(_pair_flat(k)))
        if cos.max() > _PARALLEL_COS and _unit_columns(G, tol, norms) is None:
            return None
    y, x = G[1], G[0]
    flip = (y < -tol) | ((np.abs(y) <= tol) & (x < 0))
    H = np.where(flip, -G, G)
    H = H[:, np.argsort(np.arctan2(H[1], H[0]))]
    half = 2 * H  # the edges +2h; the edges -2h follow them
    edges = np.concatenate([half, -half], axis=1)
    direc = half / np.sqrt((half * half).sum(axis=0))  # = the first k of edges / |edges|
    normals = np.empty((2 * k, 2))
    normals[:k, 0] = direc[1]  # edge direction turned -90 deg
    normals[:k, 1] = -direc[0]
    normals[k:] = -normals[:k]
    offsets = np.abs(normals[:k] @ H).sum(axis=1)
    verts = np.empty((2 * k, 2))
    verts[0] = -H.sum(axis=1)
    verts[1:] = verts[0] + edges.T[:-1].cumsum(axis=0)
    return verts, normals, np.concatenate([offsets, offsets])


@functools.lru_cache(maxsize=32)
def _zonohedron_tables(k: int):
    """Index tables of :func:`_zonohedron_generic` for k generators (read-only arrays).

    Rows come in facet order: for each generator pair (i, j), i < j, in
    ``numpy.triu_indices`` order, the facet with normal ``+n = u_i x u_j`` and
    then the one with ``-n``; R = 2 P rows for P pairs.

    * ``cross`` (4, R, 3): flat indices into the (3, k) unit columns with
      ``X[0] X[1] - X[2] X[3]`` equal to ``np.cross(u_i, u_j)`` on the +n rows
      (``a[[1, 2, 0]] b[[2, 0, 1]] - a[[2, 0, 1]] b[[1, 2, 0]]``) and to exactly
      its negative on the -n rows (the two products swapped);
    * ``jj`` (R,): the second generator of each row's pair;
    * ``own_sign`` (R, k): -1 at each row's own two generators, +1 elsewhere;
    * ``own_inf`` (R, k): inf at each row's own two generators, 0 elsewhere;
    * ``off`` (R, k) bool and ``off_f`` (R, k) float: the other generators;
    * ``corner`` (R, 4): the bits of s_i, s_j at the facet's four corners, in
      the order :func:`_zonohedron` walks them: (-,-) (+,-) (+,+) (-,+) on the
      +n facet and (+,-) (-,-) (-,+) (+,+) on the -n facet (CCW from outside);
    * ``signs`` (2^k, k): the sign vector (+-1) of each corner key, for k <= 12;
    * ``first`` (2^k,): the fill value of the first-corner table;
    * ``corners`` (4 R,): 0, 1, ... .
    """
    ii, jj = _pairs(k)
    P = ii.size
    rot1 = np.array([1, 2, 0]) * k
    rot2 = np.array([2, 0, 1]) * k
    a1, b2 = rot1 + ii[:, None], rot2 + jj[:, None]  # (P, 3) each
    a2, b1 = rot2 + ii[:, None], rot1 + jj[:, None]
    cross = np.empty((4, P, 2, 3), dtype=np.intp)
    cross[:, :, 0] = np.stack([a1, b2, a2, b1])
    cross[:, :, 1] = np.stack([a2, b1, a1, b2])
    cross = cross.reshape(4, 2 * P, 3)
    own = np.zeros((P, k), bool)
    own[np.arange(P), ii] = True
    own[np.arange(P), jj] = True
    own = np.repeat(own, 2, axis=0)
    own_sign = np.where(own, -1.0, 1.0)
    own_inf = np.where(own, np.inf, 0.0)
    off = ~own
    off_f = off.astype(float)
    pow2 = np.int64(1) << np.arange(k, dtype=np.int64)
    bi, bj = pow2[ii][:, None], pow2[jj][:, None]
    corner = np.empty((P, 2, 4), dtype=np.int64)
    corner[:, 0] = bi * np.array([0, 1, 1, 0]) + bj * np.array([0, 0, 1, 1])
    corner[:, 1] = bi * np.array([1, 0, 0, 1]) + bj * np.array([0, 0, 1, 1])
    corner = corner.reshape(2 * P, 4)
    signs = None
    if k <= 12:
        signs = ((np.arange(1 << k)[:, None] >> np.arange(k)) & 1) * 2.0 - 1.0
    first = np.full(1 << k, 8 * P)
    tables = (cross, np.repeat(jj, 2), own_sign, own_inf, off, off_f, pow2, corner, signs, first)
    for arr in tables:
        if arr is not None:
            arr.setflags(write=False)
    return (*tables, _arange(8 * P))


def _zonohedron_generic(G: NDArray[np.float64], tol: float, norms=None):
    """:func:`_zonohedron` for a generic (3, k) G without loops; None if not generic.

    The facets are one state of :func:`generic_facets`, written for a single
    matrix.  Every facet of a generic zonohedron is the parallelogram
    ``sum_{l != i, j} sign(n . h_l) h_l +- h_i +- h_j``, so each of its
    corners is ``H s`` for a sign vector ``s``, kept as the bits of an
    integer; equal corners of different facets have equal sign vectors, which
    makes the merging of duplicate vertices exact (and we check that distinct
    vertices are farther apart than the merge tolerance of
    :func:`_zonohedron`, falling back otherwise).
    """
    k = G.shape[1]
    if k < 3 or k > 20:  # sign vectors index a table of 2^k entries
        return None
    if norms is None:
        norms = _column_norms(G)
    if norms.min() <= tol:  # a zero generator
        return None
    # _unit_columns without its test for parallel generators: two columns that
    # _merge_parallel would merge (|u_i - u_j| < ANGLE_TOL) have sin < ANGLE_TOL
    # and fail the sin test below, which returns None just as that test would.
    units = G / norms
    sign = np.copysign(1.0, units[(np.abs(units) > RANK_RTOL).argmax(axis=0), _arange(k)])
    units *= sign  # canonical orientation: first clearly non-zero component positive
    H = G * sign
    cross, jj, own_sign, own_inf, off, off_f, pow2, corner, sign_table, first, corner_index = (
        _zonohedron_tables(k)
    )
    X = units.take(cross)
    c = X[0] * X[1] - X[2] * X[3]  # (2P, 3): +-np.cross of each pair's unit columns
    sin = np.sqrt((c * c).sum(axis=1))
    if (sin * norms.take(jj)).min() <= 2 * tol:
        return None
    normals = c / sin[:, None]  # (2P, 3), facet order: +n, -n per pair
    proj = normals @ H
    aproj = np.abs(proj)
    # Generic: each plane holds its own two generators (|n . h| <= ANGLE_TOL |h|,
    # the facet's in-plane test) and no third within 2 ANGLE_TOL |h| (else
    # _zonohedron would merge planes).  With r = |n . h| / (ANGLE_TOL |h|) that is
    # r <= 1 on the own pair and r > 2 elsewhere; asking r < 1 and r > 2 of the
    # rounded ratio (one reduction) implies both, and sends the borderline
    # states, one rounding away from the thresholds, to the looping code.
    if ((aproj / (ANGLE_TOL * norms) - 1.5) * own_sign).min() <= 0.5:
        return None
    offsets = (aproj * off_f).sum(axis=1)  # the in-plane pair contributes 0

    # Corner keys: the bits of the off-plane generators with n . h > 0, plus the
    # corner's own two bits (on the -n facet the off-plane bits are the others).
    keys = (((proj > 0) & off) @ pow2 + corner.T).T.ravel()  # (8P,) corners, facet order
    # The first corner with each key is a vertex, in order of first appearance.
    first = first.copy()
    np.minimum.at(first, keys, corner_index)
    owner = first[keys]  # first corner with the same key
    is_vertex = owner == corner_index
    number = is_vertex.cumsum() - 1
    kv = keys[is_vertex]
    if sign_table is not None:
        signs = sign_table[kv]
    else:
        signs = ((kv[:, None] >> _arange(k)) & 1) * 2.0 - 1.0
    vertices = signs @ H.T
    # _zonohedron merges points closer than merge_tol (max-norm); make sure no two
    # distinct vertices are that close, with room for the round-off of the Gram form:
    # the test below, or a cheap bound that implies it.  Two distinct vertices a, b
    # differ in their sign vectors; some facet f through a does not hold b (else b
    # would be a's point with a's signs), so b flips an off-plane generator of f and
    # n_f . (a - b) >= 2 delta - 4 max |n_f . h_own|, delta the smallest off-plane
    # |n . h|, and |n . h_own| < ANGLE_TOL |h| by the generic-position test.
    merge_tol = max(tol, 1e-12) * 10
    spread = float(norms.sum())  # >= |v| for every vertex v
    bound = 3 * (2 * merge_tol) ** 2 + 1e-12 * spread * spread  # >= the test's threshold
    apart = 2 * float((aproj + own_inf).min()) - 4 * ANGLE_TOL * spread
    if apart <= 0 or apart * apart <= 4 * bound:  # inconclusive (a factor 4 for round-off)
        sq = np.einsum("ij,ij->i", vertices, vertices)
        gap2 = sq[:, None] + sq[None, :] - 2.0 * (vertices @ vertices.T)
        gap2.ravel()[:: gap2.shape[0] + 1] = np.inf  # np.fill_diagonal, without its overhead
        if gap2.min() <= 3 * (2 * merge_tol) ** 2 + 1e-12 * sq.max():
            return None
    return vertices, normals, offsets, list(number[owner].reshape(-1, 4))
