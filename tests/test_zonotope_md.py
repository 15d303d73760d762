"""Zonotopes in 4 to 6 task dimensions (issue 11) against brute force, LPs and pycapacity.

The references are independent of the construction under test:

* Qhull's hull (``scipy.spatial.ConvexHull``) of all 2^k corners ``c + G s``,
  its triangulated facets merged by plane and its vertices filtered to the
  extreme points (the active facet normals span R^m: Qhull also lists corners
  that lie on an edge when two generators are parallel);
* for flat zonotopes, the same hull in the affine hull's coordinates, and the
  H-representation's support function by an LP in random directions;
* r* as the LP ``max t  s.t.  n_i . p + t <= d_i`` over Qhull's facets, the
  directional capability as the LP ``max a  s.t.  a u = c + G s, |s| <= 1``,
  and the distance from outside by exact active-set enumeration of the
  box-constrained least-squares problem (``_reference``);
* pycapacity's ``acceleration_polytope`` for the Panda's 6-D frame Jacobian.
"""

from __future__ import annotations

import itertools
import warnings

import numpy as np
import pytest
from scipy.optimize import linprog

from _reference import assert_same_facets, corner_hull, lp_directional, lp_distance
from dynmanip.capability import (
    acceleration_polytope,
    directional_capability,
    distance_to_polytope,
    margin_batch,
    signed_margin,
)
from dynmanip.ellipsoid import dynamic_manipulability_ellipsoid
from dynmanip.zonotope import (
    MAX_DIM,
    ZonotopeBatch,
    _zonohedron,
    facet_count,
    max_facet_count,
    zonotope,
    zonotope_batch,
)

TOL = 1e-8
"""Tolerance relative to the summed generator lengths (round-off of Qhull and of ours)."""


def _corners(G, c):
    signs = np.array(list(itertools.product([-1.0, 1.0], repeat=G.shape[1])))
    return signs @ G.T + c


def _scale(G):
    return float(np.linalg.norm(G, axis=0).sum()) + 1.0


def _same_points(A, B, tol):
    assert A.shape == B.shape, f"{len(A)} points, expected {len(B)}"
    assert np.linalg.norm(A[:, None] - B[None], axis=2).min(axis=1).max() <= tol
    assert np.linalg.norm(B[:, None] - A[None], axis=2).min(axis=1).max() <= tol


def check_full(G, c=None, *, vertices=True):
    """The zonotope of ``(G, c)`` against Qhull's hull of its corners."""
    G = np.asarray(G, dtype=float)
    c = np.zeros(G.shape[0]) if c is None else np.asarray(c, dtype=float)
    tol = TOL * _scale(G)
    z = zonotope(G, c)
    assert z.rank == G.shape[0] and z.faces == [] or not vertices
    pts = _corners(G, c)
    assert (z.normals @ pts.T <= z.offsets[:, None] + tol).all(), "a corner is outside"
    assert len(z.normals) <= max_facet_count(*G.shape)
    N, d, V = corner_hull(pts, tol)
    assert_same_facets(z.normals, z.offsets, N, d, tol)
    if vertices:
        _same_points(z.vertices, V, tol)
    return z


def _seeded(m, k, seed):
    return np.random.default_rng(seed).normal(size=(m, k))


# --------------------------------------------------------------------------- generic
@pytest.mark.parametrize("m", [4, 5, 6])
def test_generic_generators_give_the_hull_of_their_corners(m):
    for k in range(m, m + 3):
        G = _seeded(m, k, 10 * m + k)
        z = check_full(G, _seeded(m, 1, k)[:, 0], vertices=k <= 8)
        assert (
            len(z.normals)
            == facet_count(m, k)
            == 2 * np.prod(range(k - m + 2, k + 1)) // (np.prod(range(1, m)))
        )


def test_the_vertex_count_of_a_generic_zonotope():
    # 2 sum_{i < m} C(k - 1, i) vertices in general position
    for m, k, count in [(4, 6, 52), (4, 9, 186), (5, 7, 114), (6, 7, 126), (6, 9, 438)]:
        assert len(zonotope(_seeded(m, k, k)).vertices) == count


# --------------------------------------------------------------------------- degenerate
def _degenerate_cases(m):
    rng = np.random.default_rng(m)
    G = rng.normal(size=(m, m if m == 6 else m + 1))  # 2^k corners: Qhull's time
    w = rng.normal(size=m - 1)
    return {
        "zero": np.c_[G, np.zeros(m)],
        "parallel": np.c_[G, 2.5 * G[:, 0]],
        "opposite": np.c_[G, -0.5 * G[:, 2]],
        "duplicated": np.c_[G, G[:, 1], G[:, 1]],
        "one more in a hyperplane": np.c_[G, G[:, : m - 1] @ w],
        "two more in a hyperplane": np.c_[G, G[:, : m - 1] @ w, G[:, : m - 1] @ w[::-1]],
        "three in a 2-plane": np.c_[G, G[:, :2] @ w[:2]],
        "unit cube": np.eye(m),
        "cube and diagonal": np.c_[np.eye(m), np.ones(m)],
        "lattice": np.c_[np.eye(m), rng.integers(-1, 2, size=(m, 2))].astype(float),
    }


@pytest.mark.parametrize("m", [4, 5, 6])
@pytest.mark.parametrize(
    "case",
    [
        "zero",
        "parallel",
        "opposite",
        "duplicated",
        "one more in a hyperplane",
        "two more in a hyperplane",
        "three in a 2-plane",
        "unit cube",
        "cube and diagonal",
        "lattice",
    ],
)
def test_degenerate_generators_give_the_hull_of_their_corners(m, case):
    G = _degenerate_cases(m)[case]
    z = check_full(G, np.arange(m) - 1.0)
    if case not in ("unit cube", "cube and diagonal"):  # these two are in general position
        assert len(z.normals) < facet_count(m, G.shape[1])


def test_a_hyperplane_of_extra_generators_is_one_facet_pair_of_its_members():
    """m + 1 generators with m - 1 + 2 in one hyperplane: that plane once, not C(m+1, m-1) times."""
    m = 5
    G = _seeded(m, m - 1, 3)
    H = np.c_[G, G @ [1.0, -2.0, 0.5, 1.0], _seeded(m, 1, 4)]  # k = m + 1
    z = zonotope(H)
    n = np.linalg.svd(G)[0][:, -1]  # the normal of span(G)
    assert np.sum(np.abs(np.abs(z.normals @ n) - 1.0) < 1e-12) == 2
    # the other planes: subsets holding the last generator, minus those dependent
    check_full(H)


def test_near_parallel_generators_are_merged_within_the_angle_tolerance():
    m = 5
    G = _seeded(m, m + 1, 7)
    tilt = np.zeros(m)
    tilt[1] = 1e-12
    H = np.c_[G, 2.0 * G[:, 0] + tilt * np.linalg.norm(G[:, 0])]
    z = zonotope(H)
    ref = zonotope(np.c_[G[:, 1:], 3.0 * G[:, 0]])
    assert len(z.normals) == len(ref.normals)
    tol = TOL * _scale(H)
    assert (z.normals @ _corners(H, np.zeros(m)).T <= z.offsets[:, None] + tol).all()
    _same_points(z.vertices, ref.vertices, tol)


@pytest.mark.parametrize("m", [5, 6])
@pytest.mark.parametrize("angle", [1e-12, 1e-9, 1e-8, 1e-6])
def test_near_degenerate_generators_stay_within_the_angle_tolerance(m, angle):
    """A generator ``angle`` off parallel and one ``angle`` off a hyperplane of m - 1 others.

    Around ANGLE_TOL the construction merges or not, groups a hyperplane or not, and skips
    subsets that are dependent within it; the facets still contain every corner, the vertices'
    hull is the zonotope, and the H-representation (by LP) exceeds it by about ANGLE_TOL S only.
    """
    rng = np.random.default_rng(m)
    G = rng.normal(size=(m, m + 1))
    u = G[:, 0] / np.linalg.norm(G[:, 0])
    v = rng.normal(size=m)
    v -= v @ u * u
    v /= np.linalg.norm(v)
    n = np.linalg.svd(G[:, : m - 1])[0][:, -1]
    w = G[:, : m - 1] @ rng.normal(size=m - 1)
    H = np.c_[G, 1.7 * (np.cos(angle) * u + np.sin(angle) * v), w + angle * np.linalg.norm(w) * n]
    z = zonotope(H)
    S = _scale(H)
    pts = _corners(H, np.zeros(m))
    assert (z.normals @ pts.T - z.offsets[:, None]).max() <= 1e-12 * S
    D = rng.normal(size=(25, m))
    D /= np.linalg.norm(D, axis=1)[:, None]
    support = np.abs(D @ H).sum(axis=1)
    np.testing.assert_allclose((D @ z.vertices.T).max(axis=1), support, atol=1e-12 * S)
    for d, h in zip(D, support):
        res = linprog(-d, A_ub=z.normals, b_ub=z.offsets, bounds=(None, None), method="highs")
        assert -res.fun - h <= 2e-8 * S  # ~4e-9 measured at 1e-8; HiGHS's own tolerance is 1e-7


# --------------------------------------------------------------------------- flat
def _flat_reference(G, c, rank, tol):
    """Facets in the affine hull (its coordinates) and vertices of the flat zonotope."""
    U = np.linalg.svd(G)[0]
    B = U[:, :rank]
    P = _corners(B.T @ G, B.T @ c)
    N, d, V = corner_hull(P, tol)
    return B, N, d, V @ B.T + (c - B @ (B.T @ c))


@pytest.mark.parametrize(("m", "rank", "k"), [(4, 3, 6), (5, 3, 6), (6, 5, 8), (6, 4, 7)])
def test_flat_zonotopes_are_their_hull_in_the_affine_hull_and_equalities(m, rank, k):
    rng = np.random.default_rng(m + rank + k)
    G = rng.normal(size=(m, rank)) @ rng.normal(size=(rank, k))
    c = rng.normal(size=m)
    tol = TOL * _scale(G)
    z = zonotope(G, c)
    assert z.rank == rank and z.is_flat
    assert len(z.normals) == facet_count(rank, k) + 2 * (m - rank) <= max_facet_count(m, k)
    B, N, d, V = _flat_reference(G, c, rank, tol)
    # the facets within the hull: those whose normals lie in it
    inside = np.linalg.norm(z.normals @ B, axis=1) > 1 - 1e-9
    assert_same_facets(
        z.normals[inside] @ B,
        z.offsets[inside] - z.normals[inside] @ (c - B @ (B.T @ c)),
        N,
        d,
        tol,
    )
    # the rest are the equality pairs w . x = w . c
    W = z.normals[~inside]
    assert len(W) == 2 * (m - rank)
    np.testing.assert_allclose(W @ B, 0.0, atol=1e-9)
    np.testing.assert_allclose(z.offsets[~inside], W @ c, atol=tol)
    _same_points(z.vertices, V, tol)
    # the H-representation's support function (LP) is the zonotope's
    for d_ in rng.normal(size=(8, m)):
        res = linprog(
            -d_, A_ub=z.normals, b_ub=z.offsets + tol, bounds=(None, None), method="highs"
        )
        assert res.status == 0
        assert -res.fun == pytest.approx(d_ @ c + np.abs(d_ @ G).sum(), abs=1e-6 * _scale(G))


def test_the_facet_bound_is_reached_by_a_flat_6d_zonotope_of_7_generators():
    """Rank 4 of 7 generators: 2 C(7, 3) = 70 facets in the hull plus 2 pairs -- 74 > 42."""
    rng = np.random.default_rng(5)
    G = rng.normal(size=(6, 4)) @ rng.normal(size=(4, 7))
    z = zonotope(G)
    assert len(z.normals) == max_facet_count(6, 7) == 74 > facet_count(6, 7) == 42


def test_facet_counts_in_every_dimension():
    assert [facet_count(m, 7) for m in range(1, 7)] == [2, 14, 42, 70, 70, 42]
    assert [max_facet_count(m, 7) for m in range(1, 7)] == [2, 14, 42, 70, 72, 74]
    # m <= 3: the closed forms of before
    for k in range(10):
        assert max_facet_count(2, k) == max(2 * k, 4)
        assert max_facet_count(3, k) == max(k * (k - 1), 2 * k + 2, 6)
    with pytest.raises(ValueError, match="m >= 1"):
        facet_count(0, 3)


# --------------------------------------------------------------------------- stacks
def _mixed_stack(m):
    rng = np.random.default_rng(20 + m)
    cases = list(_degenerate_cases(m).values())
    k = max(G.shape[1] for G in cases)
    rows = [np.c_[G, np.zeros((m, k - G.shape[1]))] for G in cases]  # zero-padded: reducible
    rows += [rng.normal(size=(m, k)) for _ in range(4)]
    rows.append(rng.normal(size=(m, m - 2)) @ rng.normal(size=(m - 2, k)))  # flat
    rows.append(np.zeros((m, k)))  # a point
    G = np.array(rows)
    return G, rng.normal(size=(len(G), m))


@pytest.mark.parametrize("m", [4, 6])
def test_a_stack_equals_its_states_one_by_one(m, monkeypatch):
    G, C = _mixed_stack(m)
    batch = zonotope_batch(G, C, vertices=True)
    assert batch.normals.shape[1] == max_facet_count(m, G.shape[2])
    for i in range(len(G)):
        z = zonotope(G[i], C[i])
        f = int(batch.facet_count[i])
        np.testing.assert_array_equal(batch.normals[i, :f], z.normals)
        np.testing.assert_array_equal(batch.offsets[i, :f], z.offsets)
        assert np.isnan(batch.offsets[i, f:]).all()
        assert batch.rank[i] == z.rank
        np.testing.assert_array_equal(batch.vertices[i], z.vertices)
    # small work blocks (a state's subsets split across blocks): the same facets
    monkeypatch.setattr(_zonohedron, "BLOCK", 64)
    small = zonotope_batch(G, C)
    np.testing.assert_array_equal(small.normals, batch.normals)
    np.testing.assert_allclose(small.offsets, batch.offsets, rtol=1e-14, atol=0.0)
    np.testing.assert_array_equal(small.generic, batch.generic)


def test_a_6d_stack_needs_its_facets_and_little_more(monkeypatch):
    """200 states of 9 generators in 6-D, facets and margins (some outside): peak memory.

    With the work blocks lowered to 4096 values, what is left is the part that grows
    with the stack: the packed facets (measured: 3.1 times their size, the subset facets
    once more before packing, the SVD and the margins).
    """
    import tracemalloc

    monkeypatch.setattr(_zonohedron, "BLOCK", 1 << 12)
    N, m, k = 200, 6, 9
    rng = np.random.default_rng(1)
    G, C = rng.normal(size=(N, m, k)), 3.0 * rng.normal(size=(N, m))
    margin_batch(zonotope_batch(G[:2], C[:2]))
    tracemalloc.start()
    try:
        margins = margin_batch(zonotope_batch(G, C))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert (margins < 0).any()
    facets = N * max_facet_count(m, k) * (m + 1) * 8
    assert peak < 4 * facets


def test_vertices_of_m_ge_4_only_on_request():
    G = _seeded(5, 7, 1)
    batch = zonotope_batch(G[None], np.zeros((1, 5)))
    assert batch.vertices is None
    z = batch.item(0)
    assert "vertices" not in z.__dict__  # enumerated on first access
    assert len(z.vertices) == 114 and z.faces == []


# --------------------------------------------------------------------------- measures
def _lp_margin(N, d, p):
    """max t s.t. N p + t <= d (unit normals), by HiGHS."""
    res = linprog([-1.0], A_ub=np.ones((len(N), 1)), b_ub=d - N @ p, bounds=(None, None))
    assert res.status == 0
    return -res.fun


@pytest.mark.parametrize("m", [4, 5, 6])
def test_margin_direction_and_distance_equal_their_lps(m):
    rng = np.random.default_rng(30 + m)
    k = 7
    G = rng.normal(size=(m, k))
    cases = [G, _degenerate_cases(m)["one more in a hyperplane"]]
    for G in cases:
        c = 0.3 * rng.normal(size=m)
        z = zonotope(G, c)
        scale = _scale(G)
        N, d, _ = corner_hull(_corners(G, c), TOL * scale)
        # inside: r* is the largest ball about the point
        for p in [np.zeros(m), 0.2 * rng.normal(size=m)]:
            assert signed_margin(z, p) == pytest.approx(_lp_margin(N, d, p), abs=1e-9 * scale)
        # outside: minus the Euclidean distance
        far = c + 1.5 * scale * rng.normal(size=m) / np.sqrt(m)
        ref = lp_distance(G, c, far)
        assert ref > 0.0
        assert signed_margin(z, far) == pytest.approx(-ref, abs=1e-7 * scale)
        assert distance_to_polytope(z, far) == pytest.approx(ref, abs=1e-7 * scale)
        # directional capability, including lines that miss and that only reach behind
        for u in rng.normal(size=(4, m)):
            assert directional_capability(z, u) == pytest.approx(
                lp_directional(G, c, u), abs=1e-8 * scale
            )
        moved = z.translated(3 * scale * np.eye(m)[0])
        assert directional_capability(moved, np.eye(m)[1]) is None
        assert lp_directional(G, moved.center, np.eye(m)[1]) is None
        assert directional_capability(moved, -np.eye(m)[0]) < 0.0


def test_margins_of_a_stack_equal_those_of_its_states():
    G, C = _mixed_stack(5)
    C[::2] *= 3.0  # some states have the origin outside, some inside
    C[1::2] *= 0.01
    batch = zonotope_batch(G, C)
    margins = margin_batch(batch)
    assert (margins < 0).any() and (margins > 0).any()
    for i in range(len(G)):
        assert margins[i] == pytest.approx(signed_margin(batch.item(i)), abs=1e-12)
        one = margin_batch(ZonotopeBatch.of(zonotope(G[i], C[i])))[0]
        assert margins[i] == pytest.approx(one, abs=1e-12)
    for i in np.flatnonzero(margins < 0)[:3]:  # 3^k least-squares solves each
        assert -margins[i] == pytest.approx(lp_distance(G[i], C[i], np.zeros(5)), abs=1e-7)


def test_the_stacked_box_least_squares_equals_scipys_bvls():
    """The distance kernel of non-generic rows (and of every row in m >= 4), on a mixed stack."""
    from scipy.optimize import lsq_linear

    from dynmanip.zonotope._distance import _box_least_squares

    rng = np.random.default_rng(40)
    G = rng.normal(size=(60, 5, 8))
    G[:20] = rng.integers(-1, 2, size=(20, 5, 8))  # ties and dependent subsets
    G[20:30, :, 1] = 2.0 * G[20:30, :, 0]
    G[30:35, :, 3] = 0.0
    c = 4.0 * rng.normal(size=(60, 5))
    c[35:40] *= 0.01  # inside: distance 0
    ours = _box_least_squares(G, c)
    for Gi, ci, d in zip(G, c, ours):
        s = lsq_linear(Gi, -ci, bounds=(-1.0, 1.0), method="bvls", tol=1e-12).x
        assert d == pytest.approx(np.linalg.norm(Gi @ s + ci), abs=1e-10)
    assert (ours[35:40] < 1e-12).all() and (ours[:35] > 0).any()


# --------------------------------------------------------------------------- the Panda
@pytest.fixture(scope="module")
def panda6():
    """The Panda's 6-D frame Jacobian (pinocchio, LOCAL_WORLD_ALIGNED), mass matrix and gravity."""
    pin = pytest.importorskip("pinocchio")
    from dynmanip import load_robot
    from dynmanip.analysis import analyze

    robot = load_robot("panda")
    model = robot.pinocchio_model
    data = model.createData()
    rng = np.random.default_rng(11)
    states = []
    for q in rng.uniform(robot.q_min, robot.q_max, (2, robot.n)):
        t = analyze(robot, q).terms
        J = pin.computeFrameJacobian(model, data, q, robot.frame_id, pin.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(J[:3], t.J, atol=1e-12)  # the same frame as dynmanip's
        states.append((J, t.M, t.G))
    return robot, states


def test_the_6d_panda_polytope_equals_the_hull_of_its_torque_corners(panda6):
    robot, states = panda6
    for J, M, g in states:
        JMinv = J @ np.linalg.inv(M)
        P = acceleration_polytope(
            J, M, tau_min=robot.tau_min, tau_max=robot.tau_max, x_bias=-JMinv @ g
        )
        half, mid = 0.5 * (robot.tau_max - robot.tau_min), 0.5 * (robot.tau_max + robot.tau_min)
        G, c = JMinv * half, JMinv @ (mid - g)
        tol = TOL * _scale(G)
        N, d, V = corner_hull(_corners(G, c), tol)
        assert_same_facets(P.normals, P.offsets, N, d, tol)
        _same_points(P.vertices, V, tol)


def test_the_6d_panda_polytope_equals_pycapacity(panda6):
    with warnings.catch_warnings():  # pycapacity imports numpy.matlib (deprecated)
        warnings.simplefilter("ignore", PendingDeprecationWarning)
        from pycapacity.robot import acceleration_polytope as peer_polytope
    robot, states = panda6
    for J, M, g in states:
        peer = peer_polytope(J, M, robot.tau_max, robot.tau_min, t_bias=g)
        P = acceleration_polytope(
            J, M, tau_min=robot.tau_min, tau_max=robot.tau_max, x_bias=-J @ np.linalg.solve(M, g)
        )
        scale = _scale(P.generators)
        norms = np.linalg.norm(peer.H, axis=1)
        Hn, dn = peer.H / norms[:, None], peer.d.ravel() / norms
        unique = [0]
        for j in range(1, len(Hn)):  # pycapacity lists a plane once per subset
            if np.abs(Hn[unique] - Hn[j]).max(axis=1).min() > 1e-7:
                unique.append(j)
        assert_same_facets(P.normals, P.offsets, Hn[unique], dn[unique], 1e-8 * scale)
        _same_points(P.vertices, peer.vertices.T, 1e-7 * scale)


def test_the_6d_ellipsoid_is_the_image_of_the_unit_ball(panda6):
    robot, states = panda6
    J, M, g = states[0]
    e = dynamic_manipulability_ellipsoid(J, M, robot.tau_max)
    A = J @ np.linalg.solve(M, np.diag(robot.tau_max))
    assert e.dim == 6
    np.testing.assert_allclose(e.axes @ e.axes.T, np.eye(6), atol=1e-12)
    np.testing.assert_allclose(e.radii, np.linalg.svd(A, compute_uv=False), rtol=1e-12)
    D = np.random.default_rng(0).normal(size=(50, 6))
    support = np.linalg.norm((e.axes @ D.T) * e.radii[:, None], axis=0)
    np.testing.assert_allclose(support, np.linalg.norm(A.T @ D.T, axis=0), rtol=1e-10)


# --------------------------------------------------------------------------- gates
def test_task_dimensions_beyond_6_are_refused():
    assert MAX_DIM == 6
    M = np.eye(8)
    assert acceleration_polytope(np.eye(6, 8), M, np.ones(8)).dim == 6
    for rows in (7, 0):
        with pytest.raises(ValueError, match="J must have"):
            acceleration_polytope(np.ones((rows, 8)), M, np.ones(8))
        with pytest.raises(ValueError, match="1 to 6 rows"):
            zonotope(np.ones((rows, 8)))


@pytest.mark.parametrize("m", [1, 2, 3, 4, 6])
@pytest.mark.parametrize("k", [0, 1, 7])
def test_an_empty_stack_is_an_empty_batch(m, k):
    """Regression: zonotope_batch of N = 0 states raised IndexError when it factored the
    generators itself (only the kernel, which passed its own SVD, had the empty case)."""
    z = zonotope_batch(np.zeros((0, m, k)), np.zeros((0, m)))
    assert len(z) == 0 and z.normals.shape == (0, max_facet_count(m, k), m)
    assert z.rank.shape == (0,) and z.offsets.shape == (0, max_facet_count(m, k))
