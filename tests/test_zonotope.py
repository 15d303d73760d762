"""Zonotope vertices and facets against brute force (all 2^k corners + Qhull)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from _reference import brute_force_zonotope
from dynmanip import acceleration_polytope, zonotope


def _corners(G, c):
    k = G.shape[1]
    return np.array([c + G @ np.array(s) for s in itertools.product([-1.0, 1.0], repeat=k)])


def _same_point_sets(a, b, atol=1e-9):
    assert a.shape == b.shape, (a.shape, b.shape)
    d = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2)
    assert d.min(axis=1).max() <= atol
    assert d.min(axis=0).max() <= atol


def _same_halfspaces(n1, d1, n2, d2, atol=1e-9):
    h1 = np.column_stack([n1, d1])
    h2 = np.column_stack([n2, d2])
    _same_point_sets(h1, h2, atol)


@pytest.mark.parametrize(("m", "k"), [(2, 2), (2, 3), (2, 5), (2, 7), (3, 3), (3, 4), (3, 7)])
def test_matches_brute_force(m, k, rng):
    for _ in range(5):
        G = rng.normal(size=(m, k))
        c = rng.normal(size=m)
        z = zonotope(G, c)
        verts, normals, offsets = brute_force_zonotope(G, c)
        _same_point_sets(z.vertices, verts)
        _same_halfspaces(z.normals, z.offsets, normals, offsets)
        assert z.rank == m and not z.is_flat


def test_vertices_counter_clockwise_in_2d(rng):
    for _ in range(10):
        z = zonotope(rng.normal(size=(2, 5)), rng.normal(size=2))
        v = z.vertices
        edges = np.roll(v, -1, axis=0) - v
        turn = (
            edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1]
            - edges[:, 1] * np.roll(edges, -1, axis=0)[:, 0]
        )
        assert np.all(turn > 0)
        # Facet i is the edge from vertex i to vertex i + 1.
        np.testing.assert_allclose(np.einsum("ij,ij->i", z.normals, v), z.offsets)
        np.testing.assert_allclose(
            np.einsum("ij,ij->i", z.normals, np.roll(v, -1, axis=0)), z.offsets
        )


def test_faces_in_3d_are_ccw_from_outside(rng):
    z = zonotope(rng.normal(size=(3, 6)), rng.normal(size=3))
    assert len(z.faces) == z.normals.shape[0] == 6 * 5
    for nrm, off, face in zip(z.normals, z.offsets, z.faces):
        pts = z.vertices[face]
        np.testing.assert_allclose(pts @ nrm, off, atol=1e-12)
        area_vec = sum(np.cross(pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts)))
        assert area_vec @ nrm > 0


finite = st.floats(-10, 10, allow_nan=False, allow_infinity=False)


@settings(max_examples=60, deadline=None)
@given(G=arrays(np.float64, (3, 5), elements=finite), c=arrays(np.float64, (3,), elements=finite))
def test_vertices_satisfy_facets_and_corners_inside(G, c):
    z = zonotope(G, c)
    tol = 1e-9 * max(1.0, np.abs(G).max(), np.abs(c).max())
    assert np.all(z.normals @ z.vertices.T <= z.offsets[:, None] + tol)
    assert np.all(z.normals @ _corners(G, c).T <= z.offsets[:, None] + tol)
    np.testing.assert_allclose(np.linalg.norm(z.normals, axis=1), 1.0)
    # Every vertex is a corner of the box image.
    corners = _corners(G, c)
    d = np.linalg.norm(z.vertices[:, None] - corners[None], axis=2).min(axis=1)
    assert d.max() <= tol * 10


@settings(max_examples=60, deadline=None)
@given(G=arrays(np.float64, (2, 4), elements=finite), c=arrays(np.float64, (2,), elements=finite))
def test_support_function_equals_max_over_vertices(G, c):
    z = zonotope(G, c)
    for angle in np.linspace(0, 2 * np.pi, 7):
        d = np.array([np.cos(angle), np.sin(angle)])
        assert z.support(d) == pytest.approx(
            np.max(z.vertices @ d), abs=1e-9 * (1 + np.abs(G).sum())
        )


def test_parallel_and_zero_generators_are_merged():
    G = np.array([[1.0, 2.0, 0.0, 0.0, -1.0], [0.0, 0.0, 0.0, 1.0, 0.0]])
    z = zonotope(G)
    # Equivalent to the box [-4, 4] x [-1, 1].
    _same_point_sets(z.vertices, np.array([[-4, -1], [4, -1], [4, 1], [-4, 1.0]]))
    assert z.normals.shape == (4, 2)


def test_flat_segment_in_2d():
    z = zonotope([[1.0, 2.0], [1.0, 2.0]], [1.0, 0.0])
    assert z.rank == 1 and z.is_flat
    _same_point_sets(z.vertices, np.array([[4.0, 3.0], [-2.0, -3.0]]))
    assert z.contains([1.0, 0.0]) and z.contains([4.0, 3.0])
    assert not z.contains([1.0, 0.1]) and not z.contains([4.1, 3.1])


def test_flat_polygon_in_3d():
    z = zonotope([[1.0, 0.0, 1.0], [0.0, 1.0, 1.0], [0.0, 0.0, 0.0]], [0.0, 0.0, 2.0])
    assert z.rank == 2
    assert z.vertices.shape == (6, 3)
    np.testing.assert_allclose(z.vertices[:, 2], 2.0)
    assert z.contains([0.5, 0.5, 2.0]) and not z.contains([0.5, 0.5, 2.01])


def test_point_zonotope():
    z = zonotope(np.zeros((2, 3)), [1.0, 2.0])
    assert z.rank == 0
    np.testing.assert_array_equal(z.vertices, [[1.0, 2.0]])
    assert z.contains([1.0, 2.0]) and not z.contains([1.0, 2.1])


def test_asymmetric_limits_shift_the_box(rng):
    J = rng.normal(size=(2, 3))
    M = np.eye(3)
    P = acceleration_polytope(J, M, tau_min=[-1.0, 0.0, -2.0], tau_max=[3.0, 1.0, 2.0])
    lo, hi = np.array([-1.0, 0.0, -2.0]), np.array([3.0, 1.0, 2.0])
    corners = np.array([J @ np.where(s, hi, lo) for s in itertools.product([0, 1], repeat=3)])
    verts, normals, offsets = brute_force_zonotope(J, None, lo=lo, hi=hi)
    _same_point_sets(P.vertices, verts)
    _same_halfspaces(P.normals, P.offsets, normals, offsets)
    assert np.all(P.normals @ corners.T <= P.offsets[:, None] + 1e-9)


def test_bad_input_is_rejected():
    for rows in (0, 7):  # task dimensions 1 to 6
        with pytest.raises(ValueError, match="generators must have 1 to 6 rows"):
            zonotope(np.ones((rows, 2)))
    with pytest.raises(ValueError, match="finite"):
        zonotope([[1.0, np.nan], [0.0, 1.0]])
    with pytest.raises(ValueError, match="center"):
        zonotope(np.eye(2), [1.0, 2.0, 3.0])


def test_vertices_are_enumerated_when_first_asked_for(rng):
    """A batch item built without vertices gets the same vertices on demand, once."""
    from dynmanip.zonotope import zonotope_batch

    for m in (2, 3):
        G = rng.normal(size=(4, m, 5))
        C = rng.normal(size=(4, m))
        batch = zonotope_batch(G, C)  # facets only
        assert batch.vertices is None
        for i in range(4):
            z = batch.item(i)
            eager = zonotope(G[i], C[i])
            assert "vertices" not in z.__dict__  # nothing enumerated yet
            _same_point_sets(z.vertices, eager.vertices, atol=1e-12)
            assert z.vertices is z.vertices  # cached
            if m == 3:
                assert [f.tolist() for f in z.faces] == [f.tolist() for f in eager.faces]
