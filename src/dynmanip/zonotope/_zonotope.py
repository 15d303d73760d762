"""The zonotope of one state: its facets, and its vertices when first asked for.

A zonotope is the image of the unit box under an affine map,

.. math:: Z = \\{ c + G s : \\|s\\|_\\infty \\le 1 \\},

with centre ``c`` (m,) and generator matrix ``G`` (m, k).  The acceleration
polytope of Eq. (12) is the zonotope with ``G = J M^-1 L`` and
``c = x_bias``.  :mod:`._batch` builds zonotopes (a stack at a time).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._linalg import RANK_RTOL
from .._validation import check_vector
from ._generators import column_norms

__all__ = ["MAX_DIM", "Zonotope", "facet_count", "max_facet_count"]

MAX_DIM = 6
"""Largest task dimension m of :func:`~dynmanip.zonotope.zonotope` (a spatial
acceleration has 6 components).  The construction itself is written for any m,
but its facet count ``2 C(k, m - 1)`` grows as ``k^(m - 1)``."""


@dataclass(frozen=True)
class Zonotope:
    """A zonotope with its facets and (computed when first asked for) its vertices.

    Attributes
    ----------
    center : (m,) ndarray
        Centre of symmetry, which is also the centroid.
    generators : (m, k) ndarray
        Generators as given (zero and parallel ones included).
    normals : (f, m) ndarray
        Unit outward facet normals.
    offsets : (f,) ndarray
        Facet offsets: the zonotope is ``{x : normals @ x <= offsets}``.
    rank : int
        Dimension of the affine hull (``rank < m`` means flat).
    vertices : (v, m) ndarray
        Vertices; counter-clockwise for m = 2 (and for a flat polygon, in the
        orientation of its plane basis).  Enumerated on first access (for
        m >= 4 their number grows as ``k^(m - 1)``: ask only when needed).
    faces : list of (p,) int ndarray
        For m = 3, the vertex indices of each facet polygon, ordered
        counter-clockwise seen from outside, one per row of ``normals``
        (empty list for m = 1, 2 and m >= 4, and for flat zonotopes, whose
        "facets" are bounding inequalities rather than polygons).  Enumerated
        with the vertices.
    """

    center: NDArray[np.float64]
    generators: NDArray[np.float64]
    normals: NDArray[np.float64]
    offsets: NDArray[np.float64]
    rank: int

    @functools.cached_property
    def vertices(self) -> NDArray[np.float64]:
        """Vertices, shape (v, m); see the class attributes."""
        self._enumerate()
        return self.__dict__["vertices"]

    @functools.cached_property
    def faces(self) -> list:
        """Facet polygons (m = 3); see the class attributes."""
        self._enumerate()
        return self.__dict__["faces"]

    def _enumerate(self) -> None:
        from ._batch import zonotope_batch  # the construction module builds Zonotopes too

        batch = zonotope_batch(self.generators[None], self.center[None], vertices=True)
        cache_vertices(self, batch.vertices[0], [] if batch.faces is None else batch.faces[0])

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
        scale = column_norms(self.generators).max(initial=0.0)
        return float(membership_tolerance(np.array([scale]), self.center[None])[0])

    def contains(self, x: ArrayLike, *, atol: float | None = None) -> bool:
        """Whether the point ``x`` (m,) lies in the zonotope (boundary included)."""
        x = check_vector("x", x, self.dim)
        tol = self.tolerance if atol is None else atol
        return bool(np.all(self.normals @ x <= self.offsets + tol))

    def support(self, direction: ArrayLike) -> float:
        """Support function max over the zonotope of ``direction . x``."""
        d = check_vector("direction", direction, self.dim)
        return float(d @ self.center + np.abs(d @ self.generators).sum())

    def translated(self, shift: ArrayLike):
        """The same zonotope moved by ``shift`` (m,): same generators and normals."""
        s = check_vector("shift", shift, self.dim)
        moved = type(self)(
            center=self.center + s,
            generators=self.generators,
            normals=self.normals,
            offsets=self.offsets + self.normals @ s,
            rank=self.rank,
        )
        if "vertices" in self.__dict__:
            cache_vertices(moved, self.vertices + s, self.faces)
        return moved


def cache_vertices(z: Zonotope, vertices, faces) -> None:
    """Store the enumerated vertices and faces of ``z`` (the cached properties)."""
    z.__dict__["vertices"] = vertices
    z.__dict__["faces"] = faces


def facet_count(m: int, k: int) -> int:
    """Number of facets of an m-D zonotope of k generators in generic position.

    ``2 C(k, m - 1)``: a pair per hyperplane of m - 1 generators (2 for m = 1,
    ``2 k`` for m = 2, ``k (k - 1)`` for m = 3; 0 when k < m - 1).
    """
    _check_dims(m, k)
    return 2 * math.comb(k, m - 1)


@functools.lru_cache(maxsize=64)
def max_facet_count(m: int, k: int) -> int:
    """The most facets :func:`zonotope` can return for k generators in m dimensions.

    Degenerate (merged, dropped or flat) cases never exceed this: merging or
    grouping generators removes facets, and a flat zonotope of rank r < m has
    at most ``max_facet_count(r, k)`` facets in its hull plus one pair of
    equality facets per missing dimension.  That can exceed the generic count
    when k is close to m (m = 6, k = 7: 42 generic facets, but a rank-4
    zonotope of 7 generators has 70, so 74).
    """
    _check_dims(m, k)
    flat = [(max_facet_count(r, k) if r else 0) + 2 * (m - r) for r in range(m)]
    return max(facet_count(m, k), *flat)


def _check_dims(m: int, k: int) -> None:
    if m < 1 or k < 0:
        raise ValueError(f"need a dimension m >= 1 and k >= 0 generators, got m = {m}, k = {k}")


def membership_tolerance(
    scale: NDArray[np.float64], center: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Membership tolerance: RANK_RTOL times the largest of 1, the longest generator, |c|_inf."""
    return RANK_RTOL * np.maximum(scale, np.maximum.reduce(abs(center), axis=-1, initial=1.0))
