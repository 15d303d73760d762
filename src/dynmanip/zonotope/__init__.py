"""Exact zonotope geometry in 1 to 6 dimensions, from the generators.

A zonotope is ``{c + G s : |s|_inf <= 1}``; the acceleration polytope of
Eq. (12) is one.  Its vertices and facets follow from the generators directly:
no linear program, no generic convex hull, and degenerate cases (zero,
parallel or coplanar generators, flat zonotopes) are normal cases.  In m
dimensions every hyperplane spanned by m - 1 generators gives a pair of
facets (zonogon edges in 2-D, zonohedron parallelograms in 3-D); for m >= 4
the vertices, whose number grows as ``k^(m - 1)``, are enumerated only on
request.

* :func:`zonotope` -- one zonotope, as a :class:`Zonotope`;
* :func:`zonotope_batch` -- a stack of N zonotopes with packed facets, as a
  :class:`ZonotopeBatch` (the same construction: :func:`zonotope` is a stack
  of one);
* :func:`distance_batch` -- Euclidean distances from points, in closed form
  for generic zonotopes in 1 to 3 dimensions (else bounded least squares);
* :data:`RANK_RTOL`, :data:`ANGLE_TOL` -- the tolerances;
* :data:`MAX_DIM` -- the largest dimension, 6.
"""

from .._linalg import RANK_RTOL
from ._batch import ZonotopeBatch, zonotope, zonotope_batch
from ._distance import distance_batch
from ._generators import ANGLE_TOL
from ._zonotope import MAX_DIM, Zonotope, facet_count, max_facet_count

__all__ = [
    "ANGLE_TOL",
    "MAX_DIM",
    "RANK_RTOL",
    "Zonotope",
    "ZonotopeBatch",
    "distance_batch",
    "facet_count",
    "max_facet_count",
    "zonotope",
    "zonotope_batch",
]
