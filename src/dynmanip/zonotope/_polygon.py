"""2-D zonotopes (zonogons): edges, facets and counter-clockwise vertices, for a stack.

A zonogon of k reduced generators (none zero, no two parallel) has exactly 2k
edges: each generator h contributes the edges +2h and -2h.  Orient every
generator into the upper half-plane and sort them by angle; walking the edges
+2h in that order and then -2h traces the boundary counter-clockwise from the
vertex ``-sum h``.  Facet ``i`` is the edge from vertex ``i`` to vertex ``i + 1``.

The functions run on a stack of N zonogons and are written for N = 1 as much
as for N in the thousands (few, cheap numpy calls).
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from ._generators import ANGLE_TOL

__all__ = ["Zonogon", "zonogon", "zonogon_vertices", "zonogon_signs"]

_sum, _any = np.add.reduce, np.logical_or.reduce  # the ufuncs, without the method wrappers


class Zonogon(NamedTuple):
    """Facets of a stack of zonogons centred at the origin.

    Attributes
    ----------
    normals : (N, 2k, 2) ndarray
        Unit outward edge normals in walking order.
    offsets : (N, 2k) ndarray
        ``normals @ x <= offsets`` about the origin.
    edges : (N, 2, k) ndarray
        The generators oriented into the upper half-plane, sorted by angle:
        edge ``i < k`` is ``2 edges[:, :, i]``, edge ``k + i`` its negative.
    flip : (N, k) bool ndarray
        Which input generators were negated to orient them.
    order : (N, k) int ndarray
        Input generator of each sorted edge.
    reducible : (N,) bool ndarray
        States with a zero generator or two parallel ones: their rows are
        meaningless and must be rebuilt from reduced generators.
    """

    normals: NDArray[np.float64]
    offsets: NDArray[np.float64]
    edges: NDArray[np.float64]
    flip: NDArray[np.bool_]
    order: NDArray[np.intp]
    reducible: NDArray[np.bool_]


_TURN = np.array([[0.0, 1.0], [-1.0, 0.0]])
"""Turns (x, y) into (y, -x), by -90 degrees: the outward normal of an edge walked CCW."""


@functools.lru_cache(maxsize=128)
def _tables(N: int, k: int):
    """Read-only index tables: the state of each row, the cyclic successor of each edge."""
    rows = np.arange(N)[:, None]
    successor = np.roll(np.arange(k), -1)
    for arr in (rows, successor):
        arr.setflags(write=False)
    return rows, successor


def zonogon(
    H: NDArray[np.float64], norms: NDArray[np.float64], tol: NDArray[np.float64]
) -> Zonogon:
    """Edges and facets of the zonogons ``{H[i] s : |s|_inf <= 1}``.

    Parameters
    ----------
    H : (N, 2, k) ndarray
        Generators, k >= 1; states with a zero generator or two parallel ones
        are flagged in ``reducible``.
    norms : (N, k) ndarray
        Their lengths.
    tol : (N,) ndarray
        Absolute tolerance per state: a generator no longer than ``tol``
        counts as zero.  (A generator within ``ANGLE_TOL`` of the x axis,
        ``|y| <= ANGLE_TOL |h|``, counts as horizontal and is oriented along
        +x: so every oriented angle lies in ``[-ANGLE_TOL, pi - ANGLE_TOL)``,
        less than a half-turn, whatever the lengths of the generators.)

    Returns
    -------
    Zonogon
    """
    N, _, k = H.shape
    rows, successor = _tables(N, k)
    t = tol[:, None]
    y = H[:, 1]
    # Into the upper half-plane; one within ANGLE_TOL of horizontal is oriented along +x.  (The
    # test is on the angle, not on |y| alone: a short generator with |y| below an absolute
    # tolerance can be far from horizontal, and flipping it by its x would leave the angles
    # spanning more than a half-turn -- a walk that is not convex.)
    flip = np.where(abs(y) <= ANGLE_TOL * norms, H[:, 0], y) < 0
    Hf = np.where(flip[:, None], -H, H)
    order = np.arctan2(Hf[:, 1], Hf[:, 0]).argsort(axis=1)
    edges = Hf[rows, :, order].swapaxes(1, 2)  # (N, 2, k), sorted by angle
    norms = norms[rows, order]
    direc = edges / (norms + (norms == 0.0))[:, None]  # zero generators are flagged below
    turned = _TURN @ direc  # (N, 2, k): the outward normal of each edge +2h
    half_normals = turned.swapaxes(1, 2)
    normals = np.concatenate([half_normals, -half_normals], axis=1)  # the edges -2h, walked second
    reducible = _any(norms <= t, axis=1)
    if k > 1:  # sorted by angle, parallel generators are neighbours (cyclically: near 0 and pi)
        sines = abs(_sum(direc * turned.take(successor, axis=2), axis=1))
        reducible |= _any(sines < ANGLE_TOL, axis=1)
    half = _sum(abs(half_normals @ edges), axis=2)
    offsets = np.concatenate([half, half], axis=1)
    return Zonogon(normals, offsets, edges, flip, order, reducible)


def zonogon_vertices(z: Zonogon) -> NDArray[np.float64]:
    """Counter-clockwise vertices about the origin, shape (N, 2k, 2); vertex 0 is ``-sum h``."""
    E = z.edges
    N, _, k = E.shape
    forward = (2.0 * E).swapaxes(1, 2)
    steps = np.concatenate([-_sum(E, axis=2)[:, None], forward, -forward[:, : k - 1]], axis=1)
    return steps.cumsum(axis=1)  # vertex 0, then each edge walked in turn


def zonogon_signs(z: Zonogon) -> NDArray[np.float64]:
    """The coefficients (+-1) of the input generators at each vertex, shape (N, 2k, k).

    Vertex ``t`` of :func:`zonogon_vertices` is ``sum_l signs[:, t, l] H[:, :, l]``.
    """
    N, k = z.order.shape
    t = np.arange(2 * k)[:, None]
    s = np.arange(k)[None, :]
    # In sorted, oriented terms: +1 for the first t edges walked (t <= k), then -1 again.
    sorted_signs = np.where(t <= k, np.where(s < t, 1.0, -1.0), np.where(s < t - k, -1.0, 1.0))
    signs = np.empty((N, 2 * k, k))
    rows = np.arange(N)[:, None, None]
    signs[rows, t[None], z.order[:, None, :]] = sorted_signs[None]
    return signs * np.where(z.flip, -1.0, 1.0)[:, None, :]
