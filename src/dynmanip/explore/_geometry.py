"""Triangle meshes of the capability sets, placed in the world at a drawing scale.

Everything the explorer draws in acceleration units (the polytope, the two
ellipsoids, the acceleration-radius ball) is a :class:`Mesh` here: plain
vertex and triangle arrays in world coordinates (m), so that the drawing can
be checked without a browser.  A task vector ``a`` (m/s^2, ``m`` components
along the robot's task axes) is drawn at ``origin + scale * E a``, where
``E`` (3, m) puts the task components on their world axes and ``origin`` is
the end-effector.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "Mesh",
    "Placement",
    "ball_mesh",
    "ellipsoid_mesh",
    "polytope_edges",
    "polytope_mesh",
]

CIRCLE_POINTS = 96
"""Boundary points of a drawn ellipse or disc."""

SPHERE_SUBDIVISIONS = 3
"""Icosphere subdivisions of a drawn ellipsoid or ball (642 vertices)."""


@dataclass(frozen=True)
class Mesh:
    """A triangle mesh in world coordinates.

    Attributes
    ----------
    vertices : (V, 3) ndarray
        Vertex positions in m.
    faces : (F, 3) ndarray of int
        Vertex indices of each triangle (counter-clockwise seen from outside
        for a closed surface).
    """

    vertices: NDArray[np.float64]
    faces: NDArray[np.int64]

    @property
    def empty(self) -> bool:
        """True when there is no triangle to draw."""
        return self.faces.shape[0] == 0

    def area(self) -> float:
        """Total area of the triangles in m^2."""
        if self.empty:
            return 0.0
        a, b, c = (self.vertices[self.faces[:, i]] for i in range(3))
        return float(0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum())


EMPTY = Mesh(np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64))


@dataclass(frozen=True)
class Placement:
    """Where acceleration vectors are drawn: ``origin + scale * embed @ a``.

    Attributes
    ----------
    origin : (3,) ndarray
        World position of the end-effector (zero acceleration), m.
    scale : float
        Drawing scale, m per m/s^2.
    embed : (3, m) ndarray
        Columns: the world axis of each task component.
    """

    origin: NDArray[np.float64]
    scale: float
    embed: NDArray[np.float64]

    @classmethod
    def for_axes(cls, origin: ArrayLike, scale: float, axes) -> Placement:
        """The placement for task components along the world axes ``axes`` (indices 0-2)."""
        embed = np.zeros((3, len(axes)))
        for j, a in enumerate(axes):
            embed[a, j] = 1.0
        return cls(np.asarray(origin, dtype=float), float(scale), embed)

    @property
    def normal(self) -> NDArray[np.float64]:
        """For a 2-D task, the world axis normal to its plane (zero otherwise)."""
        if self.embed.shape[1] != 2:
            return np.zeros(3)
        return np.cross(self.embed[:, 0], self.embed[:, 1])

    def points(self, a: ArrayLike, *, lift: float = 0.0) -> NDArray[np.float64]:
        """World points of task vectors ``a`` (..., m), raised by ``lift`` m along the normal."""
        a = np.asarray(a, dtype=float)
        return self.origin + self.scale * a @ self.embed.T + lift * self.normal


def _fan(count: int, start: int = 0) -> NDArray[np.int64]:
    """Triangles of a convex polygon of ``count`` vertices numbered from ``start``."""
    if count < 3:
        return np.zeros((0, 3), dtype=np.int64)
    k = np.arange(1, count - 1)
    return np.column_stack([np.zeros_like(k), k, k + 1]) + start


def polytope_mesh(polytope, place: Placement, *, lift: float = 0.0) -> Mesh:
    """The acceleration polytope as triangles (a filled polygon for a 2-D task).

    A full-dimensional 3-D polytope is triangulated facet by facet (each facet
    polygon as a fan); a 2-D polygon, or a flat 3-D polytope (a polygon in
    its plane), as one fan.  Segments and points (rank below 2) have no
    triangles: see :func:`polytope_edges`.
    """
    V = polytope.vertices
    if polytope.rank < 2 or V.shape[0] < 3:
        return EMPTY
    pts = place.points(V, lift=lift)
    if polytope.dim == 2 or polytope.rank == 2:
        return Mesh(pts, _fan(V.shape[0]))
    tris = [(f[0], f[k], f[k + 1]) for f in polytope.faces for k in range(1, len(f) - 1)]
    return Mesh(pts, np.array(tris, dtype=np.int64).reshape(-1, 3))


def polytope_edges(polytope, place: Placement, *, lift: float = 0.0) -> NDArray[np.float64]:
    """The polytope's edges as world segments, shape (e, 2, 3).

    The boundary of a polygon, the edges of the facet polygons of a 3-D
    polytope (each once), the segment of a rank-1 polytope; none for a point.
    """
    V = polytope.vertices
    pts = place.points(V, lift=lift)
    if V.shape[0] < 2:
        return np.zeros((0, 2, 3))
    if polytope.dim == 2 or polytope.rank < 3:
        if V.shape[0] == 2:
            return pts[None]
        return np.stack([pts, np.roll(pts, -1, axis=0)], axis=1)
    pairs = np.array(
        [(f[k - 1], f[k]) for f in polytope.faces for k in range(len(f))], dtype=np.int64
    ).reshape(-1, 2)
    if not pairs.size:
        return np.zeros((0, 2, 3))
    idx = np.unique(np.sort(pairs, axis=1), axis=0)  # each edge once (two facets share it)
    return pts[idx]


@functools.lru_cache(maxsize=4)
def _unit_sphere(subdivisions: int) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """An icosphere of radius 1: vertices (V, 3), outward counter-clockwise faces (F, 3)."""
    t = (1.0 + 5.0**0.5) / 2.0
    verts = [
        (-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0),
        (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
        (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1),
    ]  # fmt: skip
    faces = [
        (0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11),
        (1, 5, 9), (5, 11, 4), (11, 10, 2), (10, 7, 6), (7, 1, 8),
        (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9),
        (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1),
    ]  # fmt: skip
    V = [np.array(v, dtype=float) / np.linalg.norm(v) for v in verts]
    for _ in range(subdivisions):
        cache: dict[tuple[int, int], int] = {}

        def middle(i: int, j: int, cache: dict = cache) -> int:
            key = (min(i, j), max(i, j))
            if key not in cache:
                p = V[i] + V[j]
                V.append(p / np.linalg.norm(p))
                cache[key] = len(V) - 1
            return cache[key]

        new = []
        for a, b, c in faces:
            ab, bc, ca = middle(a, b), middle(b, c), middle(c, a)
            new += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = new
    return np.array(V), np.array(faces, dtype=np.int64)


def _disc(center: NDArray, axes: NDArray, radii: NDArray, place: Placement, lift: float) -> Mesh:
    t = np.linspace(0.0, 2.0 * np.pi, CIRCLE_POINTS, endpoint=False)
    circle = np.column_stack([np.cos(t), np.sin(t)])
    boundary = center + (circle * radii) @ axes
    return Mesh(place.points(boundary, lift=lift), _fan(CIRCLE_POINTS))


def ellipsoid_mesh(ellipsoid, place: Placement, *, lift: float = 0.0) -> Mesh:
    """The ellipsoid ``{center + A u : |u| <= 1}`` as triangles (a filled ellipse in 2-D).

    A flat ellipsoid (a zero radius) is drawn flat; one that is a point has
    no triangles.
    """
    radii = np.asarray(ellipsoid.radii, dtype=float)
    if radii.size == 0 or radii.max(initial=0.0) <= 0.0:
        return EMPTY
    if ellipsoid.dim == 2:
        return _disc(ellipsoid.center, ellipsoid.axes, radii, place, lift)
    if ellipsoid.dim != 3:
        return EMPTY
    unit, faces = _unit_sphere(SPHERE_SUBDIVISIONS)
    pts = ellipsoid.center + (unit * radii) @ ellipsoid.axes
    return Mesh(place.points(pts, lift=lift), faces)


def ball_mesh(radius: float, m: int, place: Placement, *, lift: float = 0.0) -> Mesh:
    """The ball of radius ``radius`` (m/s^2) around zero acceleration, in ``m`` task dimensions."""
    if not radius > 0.0 or m not in (2, 3):
        return EMPTY
    axes, radii = np.eye(m), np.full(m, float(radius))
    if m == 2:
        return _disc(np.zeros(2), axes, radii, place, lift)
    unit, faces = _unit_sphere(SPHERE_SUBDIVISIONS)
    return Mesh(place.points(unit * radius, lift=lift), faces)
