"""The zonotope core on degenerate generators, against brute force (issue 10).

Near-parallel, duplicated, opposite, zero, coplanar and collinear generators,
from random property tests, named cases and near-singular real arms.  The
reference is every one of the 2^k corners ``c + G s`` (and, where the hull is
well conditioned, Qhull through ``_reference.brute_force_zonotope``).

What "agrees with the brute-force hull" can mean when generators are parallel
to within 1e-15: the hull is numerically degenerate -- vertices 1e-15 apart,
sliver facets whose normals no floating-point computation (ours or Qhull's)
resolves -- so vertex *sets* and facet *lists* are compared only on
well-conditioned inputs (``strict``).  Always compared, with tolerances
relative to ``S = sum_l |g_l|``:

* every vertex is a corner of the box image (so it lies in the zonotope) and
  lies on the boundary;
* every corner satisfies every facet (the facets contain the zonotope) and
  every facet is touched by a corner (it supports the zonotope);
* the support function of the vertices equals ``d . c + sum_l |d . g_l|`` in
  2000 random directions and every facet normal (the hull of the vertices is
  the zonotope);
* a corner that is the clear maximizer in a random direction is a vertex;
* at points inside, the smallest facet slack equals the distance to the
  boundary computed from the support function over every generator pair's
  plane (no facet is missing);
* support points are members, and points 100 S beyond them -- also within
  the plane of a thin or flat zonotope -- are not (the facets bound it).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from _reference import brute_force_zonotope, lp_radius
from dynmanip import zonotope
from dynmanip.zonotope import ANGLE_TOL, zonotope_batch

RTOL = 1e-8
"""Tolerance relative to S: merging parallel generators moves the support by at most
about 4 ANGLE_TOL S; the rest is round-off."""


def _corners(G: np.ndarray, c: np.ndarray) -> np.ndarray:
    """All 2^k points ``c + G s``, shape (2^k, m)."""
    k = G.shape[1]
    signs = np.array(list(itertools.product([-1.0, 1.0], repeat=k))).reshape(-1, k)
    return signs @ G.T + c


def _support(G: np.ndarray, c: np.ndarray, D: np.ndarray) -> np.ndarray:
    """``d . c + sum_l |d . g_l|`` for the rows d of ``D (p, m)``, shape (p,)."""
    return D @ c + np.abs(D @ G).sum(axis=1)


def _pair_normals(G: np.ndarray) -> np.ndarray:
    """Unit normals of every generator pair's plane (3-D) or generator (2-D), both signs."""
    if G.shape[0] == 2:
        N = np.stack([-G[1], G[0]], axis=1)
    else:
        ii, jj = np.triu_indices(G.shape[1], 1)
        N = np.cross(G[:, ii].T, G[:, jj].T)
    length = np.linalg.norm(N, axis=1)
    N = N[length > 0] / length[length > 0, None]
    return np.vstack([N, -N])


def assert_matches_corners(G, c, z=None, *, strict: bool | str = False, rtol: float = RTOL):
    """Check the zonotope ``z`` of ``(G, c)`` against all its corners (see the module docstring).

    Parameters
    ----------
    G : (m, k) array_like
    c : (m,) array_like
    z : Zonotope, optional
        Defaults to ``zonotope(G, c)``.
    strict : bool or "vertices"
        Also compare the vertex set (and, unless ``"vertices"``, the number of
        facets) with Qhull's hull.  Only for well-conditioned hulls: Qhull keeps
        sliver facets 1e-12 wide, and the reference's vertex filter drops
        genuine vertices of 1e-6 slivers.
    rtol : float
        Tolerance relative to the summed generator lengths.

    Returns
    -------
    Zonotope
    """
    G, c = np.asarray(G, dtype=float), np.asarray(c, dtype=float)
    m, k = G.shape
    z = zonotope(G, c) if z is None else z
    S = max(float(np.linalg.norm(G, axis=0).sum()), 1e-300)
    tol = rtol * S
    rng = np.random.default_rng(0)
    pts = _corners(G, c)
    V = z.vertices
    np.testing.assert_allclose(np.linalg.norm(z.normals, axis=1), 1.0)
    # Vertices: corners of the box image, on the boundary.
    off_corner = np.linalg.norm(V[:, None] - pts[None], axis=2).min(axis=1)
    assert off_corner.max() <= tol, f"a vertex is {off_corner.max() / S:.1e} S from every corner"
    depth = (z.normals @ V.T - z.offsets[:, None]).max(axis=0)
    assert depth.min() >= -tol, f"a vertex lies {-depth.min() / S:.1e} S inside"
    # Facets: contain every corner, each touched by one.
    gap = z.offsets[:, None] - z.normals @ pts.T
    assert gap.min() >= -tol, f"a corner lies {-gap.min() / S:.1e} S outside a facet"
    assert gap.min(axis=1).max() <= tol, "a facet does not support the zonotope"
    # The hull of the vertices is the zonotope: the same support function.
    D = rng.normal(size=(1000, m))
    D /= np.linalg.norm(D, axis=1)[:, None]
    D = np.vstack([D, z.normals])
    err = np.abs((D @ V.T).max(axis=1) - _support(G, c, D)).max()
    assert err <= tol, f"support of the vertices off by {err / S:.1e} S"
    # A clear maximizer among the corners (by 1e-6 S over every corner not at it) is a vertex.
    values = D[:1000] @ pts.T
    best = values.argmax(axis=1)
    winners, which = np.unique(best, return_inverse=True)
    far = np.linalg.norm(pts[winners][:, None] - pts[None], axis=2)[which] > tol
    clear = values.max(axis=1) - np.where(far, values, -np.inf).max(axis=1) > 1e-6 * S
    probed = np.unique(best[clear])
    if probed.size:
        miss = np.linalg.norm(pts[probed][:, None] - V[None], axis=2).min(axis=1)
        assert miss.max() <= tol, f"a probed vertex is {miss.max() / S:.1e} S from every vertex"
    # No facet missing: inner slack = distance to the boundary over every pair's plane.
    if z.rank == m and k:
        W = rng.dirichlet(np.full(len(pts), 0.3), size=50) @ pts
        W = np.vstack([W, 0.5 * (W + V[rng.integers(len(V), size=50)])])
        NB = _pair_normals(G)
        ref = (_support(G, c, NB)[:, None] - NB @ W.T).min(axis=0)
        ours = (z.offsets[:, None] - z.normals @ W.T).min(axis=0)
        assert np.abs(ours - ref).max() <= tol, "inner slack differs from the boundary distance"
    # Membership: support points in; points far beyond them (also within its plane) out.
    U = np.linalg.svd(G)[0] if k else np.eye(m)
    D4 = np.vstack([D[:200], (U[:, : m - 1] @ rng.normal(size=(m - 1, 200))).T])
    D4 /= np.linalg.norm(D4, axis=1)[:, None]
    xs = pts[(D4 @ pts.T).argmax(axis=1)]
    assert z.contains(xs[0]) and not z.contains(xs[0] + 100 * S * D4[0])
    slack = z.offsets[:, None] + z.tolerance - z.normals @ np.vstack([xs, xs + 100 * S * D4]).T
    member = (slack >= 0).all(axis=0)  # Zonotope.contains, for all the points at once
    assert member[: len(xs)].all(), "a support point is not a member"
    assert not member[len(xs) :].any(), "the facets do not bound it"
    if strict:
        Bv, Bn, _ = brute_force_zonotope(G, c)
        extra = np.linalg.norm(V[:, None] - Bv[None], axis=2).min(axis=1)
        assert extra.max() <= tol, f"a vertex is {extra.max() / S:.1e} S from Qhull's"
        missing = np.linalg.norm(Bv[:, None] - V[None], axis=2).min(axis=1)
        assert missing.max() <= tol, f"Qhull's vertex is {missing.max() / S:.1e} S from ours"
        if strict != "vertices":
            assert len(Bn) == len(z.normals), (len(Bn), len(z.normals))
    return z


# ------------------------------------------------------------------ the generators
KINDS = ("duplicate", "opposite", "near", "zero", "coplanar", "collinear", "chain", "mixed")


def _perp(g: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    w = rng.normal(size=g.shape)
    w -= (w @ g) / (g @ g) * g
    return w / np.linalg.norm(w)


def _rotated(g: np.ndarray, angle: float, rng: np.random.Generator) -> np.ndarray:
    """``g`` turned by ``angle`` (radians) towards a random perpendicular direction."""
    return np.cos(angle) * g + np.sin(angle) * np.linalg.norm(g) * _perp(g, rng)


def degenerate(m: int, kind: str, seed: int, exponent: float, count: int = 2):
    """Generators ``(m, <= 8)`` of one degenerate kind, and a centre.

    ``exponent`` sets the angles of near-parallel pairs and the tilts of
    coplanar or collinear sets: ``10**exponent`` radians.
    """
    rng = np.random.default_rng(seed)
    angle = 10.0**exponent
    base = rng.normal(size=(m, int(rng.integers(m, m + 3))))
    base *= np.exp(rng.uniform(-2, 2, size=base.shape[1]))
    cols = list(base.T)
    sign = rng.choice([-1.0, 1.0])
    for _ in range(count):
        g = base[:, int(rng.integers(base.shape[1]))]
        scale = np.exp(rng.uniform(-2, 2))
        pick = kind
        if kind == "mixed":
            pick = str(rng.choice(["duplicate", "opposite", "near", "zero"]))
        if pick == "duplicate":
            cols.append(scale * g)
        elif pick == "opposite":
            cols.append(-scale * g)
        elif pick == "near":
            cols.append(sign * scale * _rotated(g, angle, rng))
        elif pick == "zero":
            cols.append(np.zeros(m))
    if kind == "chain":  # each generator ~ANGLE_TOL from the last: merging must iterate
        g = cols[0]
        for _ in range(count + 2):
            g = sign * _rotated(g, rng.uniform(0.2, 1.6) * ANGLE_TOL, rng)
            cols.append(np.exp(rng.uniform(-1, 1)) * g)
    G = np.array(cols).T
    if kind == "coplanar" and m == 3:  # in a plane, tilted out of it by `angle` or exactly
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        G = G - np.outer(n, n @ G)
        if rng.random() < 0.5:
            G += angle * np.outer(n, rng.normal(size=G.shape[1])) * np.linalg.norm(G, axis=0)
    if kind == "collinear":
        u = rng.normal(size=m)
        G = np.outer(u, rng.normal(size=G.shape[1]))
        if rng.random() < 0.5:
            G += angle * rng.normal(size=G.shape) * np.linalg.norm(G, axis=0)
    G = G[:, rng.permutation(G.shape[1])][:, :8]
    c = rng.normal(size=m) * rng.choice([0.0, 1.0, 10.0])
    return G, c


@settings(max_examples=120, deadline=None, derandomize=True)
@given(
    kind=st.sampled_from(KINDS),
    seed=st.integers(0, 2**32 - 1),
    exponent=st.floats(-15, -6),
    count=st.integers(1, 3),
)
def test_degenerate_generators_in_2d(kind, seed, exponent, count):
    assert_matches_corners(*degenerate(2, kind, seed, exponent, count))


@settings(max_examples=200, deadline=None, derandomize=True)
@given(
    kind=st.sampled_from(KINDS),
    seed=st.integers(0, 2**32 - 1),
    exponent=st.floats(-15, -6),
    count=st.integers(1, 3),
)
def test_degenerate_generators_in_3d(kind, seed, exponent, count):
    assert_matches_corners(*degenerate(3, kind, seed, exponent, count))


@pytest.mark.parametrize("m", [2, 3])
@pytest.mark.parametrize("kind", ["duplicate", "opposite", "zero"])
def test_exact_duplicates_and_zeros_match_qhull(m, kind):
    """Exact duplicates, opposite duplicates and zero generators change nothing: Qhull agrees."""
    for seed in range(4):
        G, c = degenerate(m, kind, seed, -15.0)
        assert_matches_corners(G, c, strict=True)


@pytest.mark.parametrize("m", [2, 3])
@pytest.mark.parametrize("exponent", [-15, -12, -10, -9.5, -9, -8.5, -8, -7, -6])
def test_near_parallel_pairs(m, exponent):
    """A pair at 10^exponent rad: merged below ANGLE_TOL, a sliver facet above it."""
    for seed in range(3):
        G, c = degenerate(m, "near", seed, float(exponent), count=3)
        z = assert_matches_corners(G, c)
        if exponent <= -12:  # merged: Qhull's vertices too (its facets keep 1e-12 slivers)
            assert_matches_corners(G, c, z, strict="vertices")


@pytest.mark.parametrize("exponent", [-15, -12, -9, -6])
def test_coplanar_generators_in_3d(exponent):
    """All generators in one plane: flat (the polygon and two equality facets) or nearly so."""
    rng = np.random.default_rng(7)
    n = np.array([1.0, 2.0, -2.0]) / 3.0
    G = rng.normal(size=(3, 6))
    G -= np.outer(n, n @ G)
    for tilt in (0.0, 10.0**exponent):
        H = G + tilt * np.outer(n, rng.choice([-1.0, 1.0], 6)) * np.linalg.norm(G, axis=0)
        z = assert_matches_corners(H, [1.0, 0.0, -1.0])
        if tilt < 1e-10:
            assert z.rank == 2
        elif tilt >= 1e-6:  # (at 1e-9, the edge of the tolerances, either rank is right)
            assert z.rank == 3
        if z.rank == 2:
            np.testing.assert_allclose(abs(z.normals[-2:] @ n), 1.0)


@pytest.mark.parametrize("m", [2, 3])
def test_collinear_generators_are_a_segment(m):
    rng = np.random.default_rng(3)
    u = rng.normal(size=m)
    G = np.outer(u, [1.0, -2.0, 0.5, 0.0, 3.0])
    z = assert_matches_corners(G, np.ones(m))
    assert z.rank == 1 and z.vertices.shape == (2, m)
    np.testing.assert_allclose(abs((z.vertices - 1.0) @ u), 6.5 * (u @ u))


# ------------------------------------------------------------------ regressions
def test_parallel_chain_is_merged_until_none_is_parallel():
    """A chain of generators 0.9e-9 rad apart: one greedy pass leaves two sums parallel.

    (A 100-joint chain hit this: the rebuilt state was reducible again and its
    vertices came back as None.)
    """
    rng = np.random.default_rng(0)
    g = np.array([1.0, 0.2, -0.3])
    chain = [g]
    for _ in range(5):
        chain.append(_rotated(chain[-1], 0.9 * ANGLE_TOL, rng))
    G = np.column_stack(chain + [[0.1, 1.0, 0.0], [0.0, 0.3, 1.0]])
    z = assert_matches_corners(G, np.zeros(3))
    assert z.rank == 3 and len(z.vertices) > 0


def test_short_generator_is_oriented_by_its_angle():
    """|y| below the absolute tolerance is no test of horizontal for a short generator.

    Flipping (-1e-6, 0.9e-9) by the sign of x left the oriented angles spanning
    more than a half-turn and the walk was not convex (an extra vertex 1e-6 off).
    """
    G = np.array([[-1e-6, -1.0, 0.3], [0.9e-9, 5e-4, 1.0]])
    assert_matches_corners(G, np.zeros(2), strict=True)


def test_generators_in_one_plane_within_the_angle_tolerance_are_flat():
    """Full rank by the SVD (s3 / s1 = 1.2e-9), but every generator within ANGLE_TOL of one
    pair's plane: that plane's two facets bounded no solid (a slab)."""
    th = np.linspace(0, np.pi, 8, endpoint=False) + 0.1
    G = np.vstack([np.cos(th), np.sin(th), 0.99e-9 * np.array([0, 0, 1, -1, 1, -1, 1, -1])])
    s = np.linalg.svd(G)[1]
    assert s[2] / s[0] > 1e-9
    z = assert_matches_corners(G, np.zeros(3))
    assert z.rank == 2


def test_sliver_facets_support_the_zonotope():
    """Pairs at 1.2e-9 to 3e-9 rad: their normals are good to 1e-7 only, so the pair's own
    terms |n . h_i| are 1e-7 |h_i| and belong in the offset."""
    rng = np.random.default_rng(5)
    g = np.array([3.7, -3.2, 2.2])
    near = [_rotated(g, a * ANGLE_TOL, rng) * s for a, s in ((1.2, -0.9), (2.0, 2.0), (3.0, 1.3))]
    G = np.column_stack([[-0.05, 0.02, 0.15], g, *near, [0.28, -0.37, 1.1]])
    assert_matches_corners(G, [0.2, -0.4, -3.0])


def test_a_stack_builds_each_state_as_alone():
    """Degenerate and generic states in one stack: each row as its own zonotope."""
    cases = [degenerate(3, kind, seed, -10.0) for seed, kind in enumerate(KINDS)]
    k = max(G.shape[1] for G, _ in cases)
    G = np.zeros((len(cases), 3, k))
    C = np.zeros((len(cases), 3))
    for i, (g, c) in enumerate(cases):
        G[i, :, : g.shape[1]], C[i] = g, c
    batch = zonotope_batch(G, C, vertices=True)
    for i in range(len(cases)):
        alone = zonotope(G[i], C[i])
        z = batch.item(i)
        np.testing.assert_allclose(z.normals, alone.normals, atol=1e-12)
        np.testing.assert_allclose(z.offsets, alone.offsets, atol=1e-12)
        np.testing.assert_allclose(z.vertices, alone.vertices, atol=1e-12)
        assert_matches_corners(G[i], C[i], z)


def test_radius_of_degenerate_zonotopes_matches_the_lp_reference():
    from dynmanip import acceleration_radius

    for seed, kind in enumerate(("near", "duplicate", "chain", "mixed")):
        G, c = degenerate(3, kind, seed, -12.0)
        c = 0.1 * c
        z = assert_matches_corners(G, c)
        S = np.linalg.norm(G, axis=0).sum()
        assert acceleration_radius(z) == pytest.approx(lp_radius(G, c), abs=RTOL * S)


# ------------------------------------------------------------------ real arms
def _assert_polytope(P, radius: float) -> None:
    """An arm's acceleration polytope and r* against all its corners and the LP reference."""
    assert_matches_corners(P.generators, P.center, P)
    S = np.linalg.norm(P.generators, axis=0).sum()
    if P.rank < 3:  # flat: no interior, r* = 0
        assert radius == 0.0
    else:
        assert radius == pytest.approx(lp_radius(P.generators, P.center), abs=RTOL * S)


def test_panda_state_of_issue_10():
    """``dynmanip analyze --robot panda --q 1.765,-1e-10,2.391,-2.611,-1.39,2.419,1.438``.

    q2 = -1e-10 puts joints 1 and 3 within 1e-10 of alignment and two
    generators 2e-9 rad apart; the zonohedron code once ended in an IndexError.
    """
    import dynmanip as dm

    robot = dm.load_robot("panda")
    q = np.array([1.765, -1e-10, 2.391, -2.611, -1.39, 2.419, 1.438])
    a = dm.analyze(robot, q)
    _assert_polytope(a.polytope, a.radius)
    b = dm.analyze_batch(robot, q[None], polytopes=True)
    P = b.polytopes.item(0)
    np.testing.assert_array_equal(P.normals, a.polytope.normals)
    np.testing.assert_array_equal(P.offsets, a.polytope.offsets)
    assert b.radius[0] == a.radius


# Postures where the translational Jacobian has rank 2 (s3 / s1 < 1e-16, found by
# minimizing s3 / s1 from random starts within the limits), and classical ones with
# aligned joint axes: Panda and xArm7 q2 = 0 (axes 1 and 3), UR5 and xArm7 at zero
# (elbow straight, wrist axes aligned).
SINGULAR = {
    "panda": [
        [1.6421855079480254, -5.604282209930607e-17, -1.5707963267948966, -1.4258625098741577,
         1.5707963267948948, 2.745452371190014, 2.481184870514668],
        [2.368300418173571, 1.3204058639474534, 2.428135658276795, -0.3893584123731213,
         -1.5707963267948966, 2.745452371190014, -1.9484933448273],
        [1.765, 0.0, 2.391, -2.611, -1.39, 2.419, 1.438],
    ],
    "ur5": [
        [-3.984040084383989, -5.8514991347890515, 1.989896488166968, 5.158349831937159,
         3.141592653589793, -0.347524875613977],
        [-1.6659727470342798, 5.118778802757275, 1.9893804775678977e-16, -0.8653516098965319,
         -4.915536604683866, -1.3014994242837843],
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    ],
    "xarm7": [
        [-3.019015147780505, -0.048700009651168, 4.9878784813833486, 2.74176330423272,
         3.1415851375861523, 0.8871318032167128, -3.462513164224028],
        [1.2338312187832408, -4.152259175101795e-17, -1.5707958506038282, 1.8114739077191786,
         4.712404891000391, 0.6646018726889029, 3.8663359021107833],
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    ],
}  # fmt: skip


@pytest.mark.parametrize("name", sorted(SINGULAR))
def test_near_singular_arms(name):
    """Within 1e-12 ... 1e-4 of singular postures (and at them), one state and a stack."""
    import dynmanip as dm

    robot = dm.load_robot(name)
    rng = np.random.default_rng(10)
    Q, QD = [], []
    for posture in SINGULAR[name]:
        for distance in (0.0, 1e-12, 1e-8, 1e-4):
            step = rng.normal(size=robot.n)
            Q.append(np.array(posture) + distance * step / np.linalg.norm(step))
            QD.append(rng.normal(size=robot.n))
    Q, QD = np.array(Q), np.array(QD)
    for posture in SINGULAR[name][:2]:  # the translational Jacobian has rank 2 there
        s = np.linalg.svd(robot.jacobian(np.array(posture)))[1]
        assert s[2] < 1e-14 * s[0]
    batch = dm.analyze_batch(robot, Q, QD, polytopes=True)
    for i, (q, qd) in enumerate(zip(Q, QD)):
        a = dm.analyze(robot, q, qd)
        _assert_polytope(a.polytope, a.radius)
        P = batch.polytopes.item(i)
        np.testing.assert_allclose(P.normals, a.polytope.normals, atol=1e-12)
        np.testing.assert_allclose(P.offsets, a.polytope.offsets, rtol=1e-12, atol=1e-9)
        assert batch.radius[i] == pytest.approx(a.radius, rel=1e-12, abs=1e-9)
