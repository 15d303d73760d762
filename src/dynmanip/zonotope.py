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
    scale = _scale(G)
    tol = RANK_RTOL * scale
    if scale == 0.0:
        rank = 0
        basis = np.zeros((m, 0))
        complement = np.eye(m)
    else:
        U, s, _ = np.linalg.svd(G)
        rank = int(np.sum(s > RANK_RTOL * s[0]))
        if rank == m:
            basis, complement = np.eye(m), np.zeros((m, 0))
        else:
            basis, complement = U[:, :rank], U[:, rank:]

    local = basis.T @ G
    verts_l, normals_l, offsets_l, faces = _full_rank(local, tol)
    vertices = c + verts_l @ basis.T
    normals = normals_l @ basis.T
    offsets = offsets_l + normals @ c
    if complement.shape[1]:
        w = complement.T
        normals = np.vstack([normals, w, -w])
        offsets = np.concatenate([offsets, w @ c, -(w @ c)])
        faces = []
    return Zonotope(
        center=c,
        generators=G,
        vertices=vertices,
        normals=normals,
        offsets=offsets,
        rank=rank,
        faces=faces,
    )


def _full_rank(G: NDArray[np.float64], tol: float):
    """Vertices, normals, offsets (about the origin) and faces of a full-rank zonotope."""
    r = G.shape[0]
    if r == 0:
        return np.zeros((1, 0)), np.zeros((0, 0)), np.zeros(0), []
    if r == 1:
        h = float(np.abs(G).sum())
        return np.array([[-h], [h]]), np.array([[-1.0], [1.0]]), np.array([h, h]), []
    if r == 2:
        verts, normals, offsets = _polygon(G, tol)
        return verts, normals, offsets, []
    return _zonohedron(G, tol)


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


def _zonohedron(G: NDArray[np.float64], tol: float):
    """Vertices, facets and facet polygons of a full-rank 3-D zonotope."""
    H = _merge_parallel(G, tol)
    units = H / np.linalg.norm(H, axis=0)
    p = H.shape[1]
    plane_normals: list[NDArray[np.float64]] = []
    for i in range(p):
        for j in range(i + 1, p):
            nrm = np.cross(units[:, i], units[:, j])
            nrm /= np.linalg.norm(nrm)  # distinct directions, so never zero
            if not any(np.linalg.norm(np.cross(nrm, other)) < ANGLE_TOL for other in plane_normals):
                plane_normals.append(nrm)

    normals: list[NDArray[np.float64]] = []
    offsets: list[float] = []
    face_points: list[NDArray[np.float64]] = []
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

    vertices: list[NDArray[np.float64]] = []
    faces: list[NDArray[np.int64]] = []
    merge_tol = max(tol, 1e-12) * 10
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
