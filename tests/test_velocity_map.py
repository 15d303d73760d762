"""Tests of the velocity-bias map (issue 6): H_k, tight beta, the bias set, the robust radius.

Every claim is checked against a second route: H_k against the library's
and an independent sympy x_vel; beta against 1e5 sampled unit velocities and
a multi-start optimizer; the robust radius against acceleration radii of
polytopes computed directly at sampled velocities.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from scipy.optimize import minimize  # noqa: E402

from _reference import PlanarChainLagrangian  # noqa: E402
from dynmanip import (  # noqa: E402
    Robot,
    acceleration_polytope,
    acceleration_radius,
    chiacchio3,
    dynamics_terms,
    planar_chain,
)
from dynmanip.plotting import (  # noqa: E402
    plot_robust_radius,
    plot_velocity_bias_set,
    plot_velocity_manipulability,
)
from dynmanip.velocity_map import (  # noqa: E402
    check_hessians,
    directional_displacement,
    polarize_quadratic,
    robust_polygon,
    robustness_along,
    scale_hessians,
    tight_beta,
    velocity_analysis,
    velocity_bias_set,
    velocity_hessians,
    velocity_map,
    velocity_robustness,
    x_vel_from_hessians,
)

DATA = Path(__file__).parent / "data"
CASE_A_Q = np.array([np.pi / 2, -np.pi / 2, -np.pi / 2])


@pytest.fixture(scope="module")
def arm():
    return chiacchio3()


@pytest.fixture(scope="module")
def spatial3():
    return Robot.from_urdf(DATA / "spatial3.urdf", "tip")


@pytest.fixture(scope="module")
def reference3():
    return PlanarChainLagrangian([1.0, 0.8, 0.5], [4.0, 2.0, 0.6], gravity=9.81)


def _unit(rng, count, n):
    u = rng.normal(size=(count, n))
    return u / np.linalg.norm(u, axis=1, keepdims=True)


def _random_hessians(rng, m, n):
    A = rng.normal(size=(m, n, n))
    return A + A.transpose(0, 2, 1)


def _direct_radius(robot, q, qd):
    """r* of the polytope at (q, qd), straight from Eq. (12) -- no H involved."""
    t = dynamics_terms(robot, q, qd)
    P = acceleration_polytope(
        t.J, t.M, tau_min=robot.tau_min, tau_max=robot.tau_max, x_bias=t.x_bias
    )
    return acceleration_radius(P)


# ----------------------------------------------------------------------------- H_k
def test_polarization_recovers_known_quadratic_forms():
    rng = np.random.default_rng(1)
    H = _random_hessians(rng, 3, 5)
    got = polarize_quadratic(lambda x: x_vel_from_hessians(H, x), 5)
    np.testing.assert_allclose(got, H, rtol=0, atol=1e-13)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_hessians_reproduce_x_vel_planar(arm, reference3, seed):
    """H_k reproduces x_vel to 1e-10, against the library and an independent sympy model."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, 3)
    H = velocity_hessians(arm, q)
    np.testing.assert_array_equal(H, H.transpose(0, 2, 1))
    J, M = reference3.jacobian(q), reference3.mass_matrix(q)
    for qd in rng.uniform(-4, 4, (10, 3)):
        lib = dynamics_terms(arm, q, qd).x_vel
        ref = -J @ np.linalg.solve(M, reference3.coriolis(q, qd)) + reference3.jdot_qdot(q, qd)
        quad = x_vel_from_hessians(H, qd)
        np.testing.assert_allclose(quad, lib, rtol=0, atol=1e-10)
        np.testing.assert_allclose(quad, ref, rtol=0, atol=1e-10)


def test_hessians_reproduce_x_vel_spatial(spatial3):
    rng = np.random.default_rng(3)
    for q in rng.uniform(-2, 2, (3, 3)):
        H = velocity_hessians(spatial3, q)
        assert H.shape == (3, 3, 3)
        QD = rng.uniform(-5, 5, (10, 3))
        got = x_vel_from_hessians(H, QD)
        want = np.array([dynamics_terms(spatial3, q, qd).x_vel for qd in QD])
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-10)


def test_case_a_hessians_match_paper_x_vel(arm):
    H = velocity_hessians(arm, CASE_A_Q)
    np.testing.assert_allclose(x_vel_from_hessians(H, [1, 1, 1]), [1.072, 3.697], atol=5e-4)


def test_hessian_validation():
    with pytest.raises(ValueError, match="H must have shape"):
        check_hessians(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="symmetric"):
        check_hessians([[[0.0, 1.0], [0.0, 0.0]]])
    with pytest.raises(ValueError, match="task rows"):
        check_hessians(np.zeros((4, 2, 2)))
    with pytest.raises(ValueError, match="finite"):
        check_hessians([[[np.nan, 0.0], [0.0, 0.0]]])
    with pytest.raises(ValueError, match="qd_scale must be positive"):
        scale_hessians(np.zeros((2, 2, 2)), [1.0, 0.0])
    with pytest.raises(ValueError, match="qd must have 2"):
        x_vel_from_hessians(np.zeros((2, 2, 2)), [1.0, 2.0, 3.0])


# ----------------------------------------------------------------------- tight beta
def _check_beta_against_samples(H, rng, *, within=0.01, count=100_000):
    b = tight_beta(H)
    X = x_vel_from_hessians(H, _unit(rng, count, H.shape[1]))
    sampled = np.linalg.norm(X, axis=1).max()
    assert sampled <= b.beta * (1 + 1e-12), (sampled, b.beta)
    assert b.beta <= b.upper and b.gap < 1e-6
    np.testing.assert_allclose(np.linalg.norm(x_vel_from_hessians(H, b.qd)), b.beta, rtol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(b.qd), 1.0, rtol=1e-12)
    if within is not None:
        assert sampled >= (1 - within) * b.beta, (sampled, b.beta)
    return b, sampled


def test_tight_beta_case_a_bounds_samples_and_paper(arm):
    """No sampled unit qd exceeds the exact beta; the best sample is within 1%.

    The paper's empirical beta = 1.28 along qd ~ [1, 1, 1] must not exceed it.
    """
    H = velocity_hessians(arm, CASE_A_Q)
    b, _ = _check_beta_against_samples(H, np.random.default_rng(10))
    along = np.linalg.norm(x_vel_from_hessians(H, np.ones(3) / np.sqrt(3)))
    assert round(along, 2) == 1.28
    assert along < b.beta
    # regression value: our own beta, bounded by the samples above; guards against drift
    np.testing.assert_allclose(b.beta, 1.30838476, atol=1e-7)


@pytest.mark.parametrize("seed", [11, 12])
def test_tight_beta_planar_and_spatial_random_configurations(arm, spatial3, seed):
    rng = np.random.default_rng(seed)
    for robot in (arm, spatial3):
        H = velocity_hessians(robot, rng.uniform(-2.5, 2.5, 3))
        _check_beta_against_samples(H, rng)


@pytest.mark.parametrize(("m", "n"), [(2, 2), (2, 6), (3, 2), (3, 4), (3, 7)])
def test_tight_beta_matches_multistart_optimizer(m, n):
    """Random Hessians: beta is never beaten by a local optimizer from 30 starts."""
    rng = np.random.default_rng(100 + 10 * m + n)
    H = _random_hessians(rng, m, n)
    b = tight_beta(H)

    def neg(z):
        u = z / np.linalg.norm(z)
        return -np.linalg.norm(x_vel_from_hessians(H, u))

    found = max(-minimize(neg, z0, method="BFGS").fun for z0 in rng.normal(size=(30, n)))
    assert found <= b.beta * (1 + 1e-9)
    assert found >= b.beta * (1 - 1e-6)  # the optimizer finds the same maximum
    _check_beta_against_samples(H, rng, within=None, count=20_000)


def test_tight_beta_closed_forms():
    # |x_vel| = |qd|^2 for every qd: a flat maximum over every direction
    circle = tight_beta([[[1.0, 0.0], [0.0, -1.0]], [[0.0, 1.0], [1.0, 0.0]]])
    np.testing.assert_allclose(circle.beta, 1.0, rtol=1e-12)
    assert circle.upper <= 1.0 + 1e-6
    one = tight_beta([[[1.0, 0.0], [0.0, -3.0]]])
    assert one.beta == 3.0 and one.direction.tolist() == [-1.0]
    zero = tight_beta(np.zeros((2, 3, 3)))
    assert zero.beta == 0.0 and zero.upper == 0.0
    with pytest.raises(ValueError, match="rtol"):
        tight_beta(np.eye(2)[None], rtol=0.0)


def test_directional_displacement_extremes(arm):
    rng = np.random.default_rng(4)
    H = velocity_hessians(arm, rng.uniform(-2, 2, 3))
    vm = velocity_map(H)
    U = _unit(rng, 50_000, 3)
    X = x_vel_from_hessians(H, U)
    for k, d in enumerate(vm.axes):
        assert X[:, k].max() <= d.max + 1e-12 and X[:, k].min() >= d.min - 1e-12
        np.testing.assert_allclose(vm.x_vel(d.qd_max)[k], d.max, atol=1e-12)
        np.testing.assert_allclose(vm.x_vel(d.qd_min)[k], d.min, atol=1e-12)
    d = directional_displacement(H, [1.0, 1.0])
    np.testing.assert_allclose(d.direction, [2**-0.5, 2**-0.5])
    assert (X @ d.direction).max() <= d.max + 1e-12


# ------------------------------------------------------------------ velocity-bias set
def _hull_violation(bias_set, points, num=2000):
    """Largest u . x - h(u) over directions u and points x (> 0: outside the hull)."""
    H = bias_set.H
    if bias_set.dim == 2:
        t = np.linspace(0, 2 * np.pi, num, endpoint=False)
        U = np.column_stack([np.cos(t), np.sin(t)])
    else:
        U = _unit(np.random.default_rng(0), num, 3)
    lam = np.linalg.eigvalsh(np.tensordot(U, H, axes=([1], [0])))[:, -1]
    h = bias_set.speed**2 * np.maximum(lam, 0.0)
    return float((points @ U.T - h).max())


@pytest.mark.parametrize("which", ["planar", "spatial"])
def test_bias_set_contains_samples_and_boundary_is_attained(arm, spatial3, which):
    robot = arm if which == "planar" else spatial3
    rng = np.random.default_rng(5)
    H = velocity_hessians(robot, rng.uniform(-2, 2, 3))
    S = velocity_bias_set(H, speed=2.0, num=400)
    qd = _unit(rng, 20_000, 3) * 2.0 * rng.uniform(0, 1, (20_000, 1)) ** (1 / 3)
    assert _hull_violation(S, x_vel_from_hessians(H, qd)) <= 1e-9
    # boundary points are produced by their qd, of norm speed (or 0)
    np.testing.assert_allclose(x_vel_from_hessians(H, S.qd), S.boundary, atol=1e-12)
    norms = np.linalg.norm(S.qd, axis=1)
    assert np.all(np.isclose(norms, 2.0) | (norms == 0))
    np.testing.assert_allclose(np.einsum("ij,ij->i", S.boundary, S.directions), S.support)
    assert abs(_hull_violation(S, S.boundary)) <= 1e-9  # on the hull boundary
    assert S.support_function(S.directions[7]) == pytest.approx(S.support[7])
    assert S.convex == (S.dim == 2)
    if S.dim == 2:
        x, y = S.boundary.T
        assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) > 0  # CCW
    else:
        assert S.faces.shape[1] == 3 and S.faces.max() < len(S.boundary)


def test_bias_set_scales_with_speed_squared(arm):
    H = velocity_hessians(arm, CASE_A_Q)
    a, b = velocity_bias_set(H, speed=1.0), velocity_bias_set(H, speed=3.0)
    np.testing.assert_allclose(b.boundary, 9.0 * a.boundary, atol=1e-12)


def test_bias_set_is_convex_for_two_joints():
    """m = 2, n = 2: the sphere's image is an ellipse *curve*, yet the ball's image is convex.

    Every midpoint of two attained displacements lies on a segment from 0 to
    the ellipse, i.e. is itself attained.
    """
    two = planar_chain([1.0, 0.7], [2.0, 1.0], tau_limits=[50, 20])
    H = velocity_hessians(two, [0.4, 1.1])
    th = np.linspace(0, np.pi, 200_001)
    W = x_vel_from_hessians(H, np.column_stack([np.cos(th), np.sin(th)]))
    # W is not convex: the mean of two of its points is generally not on it
    rng = np.random.default_rng(6)
    worst = 0.0
    for a, b in rng.uniform(0, np.pi, (100, 2)):
        y = 0.5 * (
            x_vel_from_hessians(H, [np.cos(a), np.sin(a)])
            + x_vel_from_hessians(H, [np.cos(b), np.sin(b)])
        )
        t = np.clip(W @ y / np.sum(W**2, axis=1), 0, 1)
        worst = max(worst, np.linalg.norm(W * t[:, None] - y, axis=1).min() / np.linalg.norm(y))
    assert worst < 1e-4


def test_bias_set_can_be_nonconvex_in_3d():
    """m = 3: (0, 0, 1) is the midpoint of x_vel(e1) and x_vel(e2) but not attained."""
    H = np.zeros((3, 3, 3))
    H[0, :2, :2] = [[1, 0], [0, -1]]
    H[1, :2, :2] = [[0, 1], [1, 0]]
    H[2, :2, :2] = np.eye(2)
    mid = 0.5 * (x_vel_from_hessians(H, [1, 0, 0]) + x_vel_from_hessians(H, [0, 1, 0]))
    np.testing.assert_allclose(mid, [0, 0, 1])
    S = velocity_bias_set(H, num=600)
    assert _hull_violation(S, mid[None]) <= 1e-12  # in the hull
    qd = _unit(np.random.default_rng(7), 50_000, 3) * np.random.default_rng(8).uniform(
        0, 1, (50_000, 1)
    ) ** (1 / 3)
    gap = np.linalg.norm(x_vel_from_hessians(H, qd) - mid, axis=1).min()
    assert gap > 0.5  # exactly 1/sqrt(2) away from the set
    assert not S.convex


def test_bias_set_validation(arm):
    H = velocity_hessians(arm, CASE_A_Q)
    with pytest.raises(ValueError, match="speed"):
        velocity_bias_set(H, speed=-1.0)
    with pytest.raises(ValueError, match="num"):
        velocity_bias_set(H, num=3)
    with pytest.raises(ValueError, match="m = 2 or 3"):
        velocity_bias_set(H[:1])


# -------------------------------------------------------------------- robust radius
def test_polytope_only_translates_with_velocity(arm, spatial3):
    rng = np.random.default_rng(9)
    for robot in (arm, spatial3):
        q = rng.uniform(-2, 2, 3)
        va = velocity_analysis(robot, q)
        for qd in rng.uniform(-3, 3, (3, 3)):
            t = dynamics_terms(robot, q, qd)
            P = acceleration_polytope(
                t.J, t.M, tau_min=robot.tau_min, tau_max=robot.tau_max, x_bias=t.x_bias
            )
            np.testing.assert_allclose(P.normals, va.polytope.normals, atol=1e-12)
            shifted = va.polytope.offsets + P.normals @ x_vel_from_hessians(va.H, qd)
            np.testing.assert_allclose(P.offsets, shifted, atol=1e-9)


def _sampled_radii(va, speed, rng, count):
    """r* at sampled qd of norm ``speed``, vectorized through H (exact given H)."""
    qd = _unit(rng, count, va.H.shape[1]) * speed
    X = x_vel_from_hessians(va.H, qd)
    rob = va.robustness
    return qd, np.maximum(0.0, (rob.offsets + X @ rob.normals.T).min(axis=1))


@pytest.mark.parametrize("q", [CASE_A_Q, np.array([0.9, -1.2, 0.7])], ids=["caseA", "other"])
def test_robust_radius_bounds_and_is_tight_planar(arm, q):
    """r*(q, v) <= r*(q, qd) for sampled |qd| = v, and within 1% of their minimum.

    The minimum over |qd| = v is ``radius_at_speed(v)``; the issue's r*(q, v)
    is over |qd| <= v, ``radius(v) = min(r*(q, 0), radius_at_speed(v))``.
    Both are checked against samples, the direct route on a subset.
    """
    va = velocity_analysis(arm, q)
    rob = va.robustness
    rng = np.random.default_rng(13)
    for v in (1.0, 3.0, rob.safe_speed, 0.9 * rob.zero_speed):
        qd, radii = _sampled_radii(va, v, rng, 100_000)
        bound, exact = rob.radius(v), rob.radius_at_speed(v)
        assert bound <= exact + 1e-12
        assert radii.min() >= exact - 1e-9
        assert radii.min() <= 1.01 * exact
        # the ball |qd| <= v: include slower samples and qd = 0
        slower = _sampled_radii(va, 0.5 * v, rng, 20_000)[1]
        ball = np.concatenate([[rob.stationary_radius], radii, slower])
        assert ball.min() >= bound - 1e-9 and ball.min() <= 1.01 * bound
        for row in qd[:60]:  # straight from Eq. (12), no H involved
            assert _direct_radius(arm, q, row) >= bound - 1e-9
        worst = rob.worst_qd(v)
        assert np.linalg.norm(worst) <= v + 1e-12
        assert _direct_radius(arm, q, worst) == pytest.approx(bound, abs=1e-8)


def test_robust_radius_bounds_spatial(spatial3):
    rng = np.random.default_rng(14)
    q = np.array([0.3, -0.6, 1.1])
    va = velocity_analysis(spatial3, q)
    rob = va.robustness
    assert rob.stationary_radius > 0 and np.isfinite(rob.zero_speed)
    for v in (2.0, rob.safe_speed):
        qd, radii = _sampled_radii(va, v, rng, 50_000)
        assert radii.min() >= rob.radius(v) - 1e-9
        assert radii.min() <= 1.05 * rob.radius_at_speed(v)
        for row in qd[:40]:
            assert _direct_radius(spatial3, q, row) >= rob.radius(v) - 1e-9
        assert _direct_radius(spatial3, q, rob.worst_qd(v)) == pytest.approx(
            rob.radius(v), abs=1e-8
        )


@pytest.mark.parametrize("fraction", [0.25, 0.5, 0.9, 1.0])
def test_safe_speed_consistent_with_radius_curve(arm, spatial3, fraction):
    for robot, q in (
        (arm, CASE_A_Q),
        (arm, np.array([0.9, -1.2, 0.7])),
        (spatial3, [0.3, -0.6, 1.1]),
    ):
        rob = velocity_analysis(robot, q, fraction=fraction).robustness
        r0, vs, vz = rob.stationary_radius, rob.safe_speed, rob.zero_speed
        assert rob.fraction == fraction and vs == rob.safe_speed_for(fraction)
        assert 0 <= vs <= vz < np.inf
        assert rob.radius(vs) >= fraction * r0 * (1 - 1e-12)
        assert rob.radius(vs + max(1e-6 * vs, 1e-3)) < fraction * r0
        assert rob.radius(vz) == pytest.approx(0.0, abs=1e-9 * r0)
        assert rob.radius(vz * (1 - 1e-6)) > 0
        v = np.linspace(0, 1.2 * vz, 500)
        curve = rob.radius(v)
        assert np.all(np.diff(curve) <= 1e-12)  # non-increasing
        np.testing.assert_allclose(curve, np.minimum(r0, rob.radius_at_speed(v)))
        # the speed-axis crossing of the sampled curve agrees with the closed form
        crossing = v[np.argmax(curve < fraction * r0)] if fraction < 1 else None
        if crossing is not None:
            assert abs(crossing - vs) <= v[1]
    assert rob.safe_speed_for(0.0) == rob.zero_speed


def test_case_a_safe_speed_value(arm):
    rob = velocity_analysis(arm, CASE_A_Q).robustness
    # regression values of our own output; the closed forms behind them are checked
    # against sampled polytopes in test_robust_radius_* above
    np.testing.assert_allclose(rob.stationary_radius, 18.0835586, atol=1e-6)
    np.testing.assert_allclose(rob.safe_speed, 5.1368813, atol=1e-6)
    np.testing.assert_allclose(rob.zero_speed, 5.7848323, atol=1e-6)
    # at rest and slowly, the binding facet is one that every velocity pushes outwards
    binding = int(np.argmin(rob.offsets))
    assert rob.facet_eigenvalues[binding] > 0
    assert rob.radius(3.0) == rob.stationary_radius < rob.radius_at_speed(3.0)


def test_robust_polygon_is_intersection_of_translates(arm):
    va = velocity_analysis(arm, CASE_A_Q)
    rob, v = va.robustness, 5.0
    poly = robust_polygon(rob, v)
    assert len(poly) >= 3
    rng = np.random.default_rng(15)
    X = x_vel_from_hessians(va.H, _unit(rng, 20_000, 3) * v * rng.uniform(0, 1, (20_000, 1)))
    # each vertex lies in every translated polytope ...
    slack = rob.offsets[None, None] + (X @ rob.normals.T)[:, None] - (poly @ rob.normals.T)[None]
    assert slack.min() >= -1e-9
    # ... and on the boundary of one of them: a tight robust facet i is reached exactly by
    # the translate at v * facet_qd[i] (or at qd = 0 when no velocity pulls facet i inwards)
    robust = rob.robust_offsets(v)
    for p in poly:
        i = int(np.argmin(robust - rob.normals @ p))
        assert robust[i] - rob.normals[i] @ p <= 1e-9
        qd = v * rob.facet_qd[i] if rob.facet_eigenvalues[i] < 0 else np.zeros(3)
        shifted = rob.offsets[i] + rob.normals[i] @ x_vel_from_hessians(va.H, qd)
        assert shifted == pytest.approx(robust[i], abs=1e-9)


def test_robustness_degenerate_cases(arm):
    # stretched arm: J has rank 1, the polytope is flat, every radius is 0
    va = velocity_analysis(arm, [0.0, 0.0, 0.0])
    assert va.robustness.flat and va.robustness.stationary_radius == 0.0
    assert va.robustness.safe_speed == 0.0 == va.robustness.zero_speed
    assert va.robustness.radius(1.0) == 0.0
    # no velocity effect at all: nothing ever shrinks the radius
    rob = velocity_robustness(np.eye(2), np.eye(2), np.zeros((2, 2, 2)), [1.0, 2.0])
    assert rob.safe_speed == np.inf and rob.zero_speed == np.inf and rob.radius(10.0) == 1.0
    # zero acceleration already outside the stationary polytope (too much gravity)
    rob = velocity_robustness(
        np.eye(2), np.eye(2), np.ones((2, 2, 2)), [1.0, 1.0], x_grav=[0.0, -3.0]
    )
    assert rob.stationary_radius == 0.0 and rob.safe_speed == 0.0 == rob.zero_speed


def test_robustness_plain_array_example():
    H = [[[-1.0, 0], [0, 0]], [[0, 0], [0, 0]]]
    rob = velocity_robustness(np.eye(2), np.eye(2), H, tau_min=[-1, -1], tau_max=[1, 1])
    assert rob.radius(0.5) == 0.75
    np.testing.assert_allclose(rob.safe_speed, np.sqrt(0.5))
    np.testing.assert_allclose(rob.worst_qd(0.5), [0.5, 0.0], atol=1e-15)


def test_robustness_validation(arm):
    J, M = np.eye(2), np.eye(2)
    H = np.zeros((2, 2, 2))
    with pytest.raises(ValueError, match="fraction"):
        velocity_robustness(J, M, H, [1.0, 1.0], fraction=0.0)
    with pytest.raises(ValueError, match="H must have shape"):
        velocity_robustness(J, M, np.zeros((2, 3, 3)), [1.0, 1.0])
    with pytest.raises(ValueError, match="torque limits"):
        velocity_robustness(J, M, H)
    rob = velocity_robustness(J, M, H, [1.0, 1.0])
    with pytest.raises(ValueError, match="speed"):
        rob.radius(-1.0)
    with pytest.raises(ValueError, match="fraction"):
        rob.safe_speed_for(1.5)
    with pytest.raises(ValueError, match="q must have 3"):
        velocity_analysis(arm, [0.0, 0.0])
    with pytest.raises(ValueError, match="qd_scale"):
        velocity_analysis(arm, CASE_A_Q, qd_scale=[1.0, -1.0, 1.0])


def test_velocity_limits_scaling(arm):
    """With qd = D w, the map and the robust radius are in units of w."""
    limits = np.array([2.0, 3.0, 5.0])
    va = velocity_analysis(arm, CASE_A_Q, qd_scale=limits)
    plain = velocity_analysis(arm, CASE_A_Q)
    rng = np.random.default_rng(16)
    W = _unit(rng, 200, 3)
    np.testing.assert_allclose(
        x_vel_from_hessians(va.H, W), x_vel_from_hessians(plain.H, W * limits), atol=1e-12
    )
    v = 0.8 * va.robustness.zero_speed
    for w in W[:30]:
        assert _direct_radius(arm, CASE_A_Q, v * w * limits) >= va.robustness.radius(v) - 1e-9
    d = va.to_dict(1.0)
    assert d["qd_scale"] == limits.tolist()


# ---------------------------------------------------------- a priori vs a posteriori
def test_robustness_along_case_a_sweep(arm):
    w = np.linspace(0, 4, 41)
    res = robustness_along(arm, np.tile(CASE_A_Q, (41, 1)), w[:, None] * np.ones(3))
    np.testing.assert_allclose(res.speed, np.sqrt(3) * w)
    assert res.violations() == 0
    assert np.all(res.margin >= -1e-9)
    assert np.all(res.robust_radius <= res.robust_radius_at_speed + 1e-12)
    np.testing.assert_allclose(res.actual_radius[0], res.stationary_radius[0])
    assert res.actual_radius[-1] == 0.0 and res.robust_radius[-1] == 0.0
    assert set(res.columns()) >= {"speed", "actual_radius", "robust_radius"}


def test_robustness_along_random_spatial_states(spatial3):
    rng = np.random.default_rng(17)
    Q = rng.uniform(-2, 2, (15, 3))
    QD = rng.uniform(-6, 6, (15, 3))
    res = robustness_along(spatial3, Q, QD, with_beta=True)
    assert res.violations() == 0
    assert np.all(res.x_vel_norm <= res.beta * res.speed**2 * (1 + 1e-9))


def test_robustness_along_validation(arm):
    with pytest.raises(ValueError, match=r"QD must have the shape of Q \(3, 3\)"):
        robustness_along(arm, np.zeros((3, 3)), np.zeros((2, 3)))
    with pytest.raises(ValueError, match="QD must have shape"):
        robustness_along(arm, np.zeros((3, 3)), np.zeros((3, 2)))


# ------------------------------------------------------------------------ plotting
def test_plot_velocity_manipulability_planar(arm):
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Polygon

    va = velocity_analysis(arm, CASE_A_Q)
    ax = plot_velocity_manipulability(
        va, 2.0, arm_points=arm.link_points(CASE_A_Q)[:, :2], scale=0.02, qd=[1, 1, 1]
    )
    polys = [p for p in ax.patches if isinstance(p, Polygon)]
    assert len(polys) >= 3  # stationary polytope, robust polytope, bias set (+ qd polytope)
    assert any(isinstance(p, Circle) for p in ax.patches)
    labels = [p.get_label() for p in polys]
    assert "polytope at rest" in labels and any("centre reachable" in lb for lb in labels)
    plt.close(ax.figure)


def test_plot_bias_set_3d_and_radius_curve(spatial3):
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    va = velocity_analysis(spatial3, [0.3, -0.6, 1.1])
    ax = plot_velocity_bias_set(va.bias_set(2.0, num=200))
    assert any(isinstance(c, Poly3DCollection) for c in ax.collections)
    plt.close(ax.figure)
    ax = plot_velocity_manipulability(va, 2.0)
    assert sum(isinstance(c, Poly3DCollection) for c in ax.collections) >= 2
    plt.close(ax.figure)

    rob = va.robustness
    ax = plot_robust_radius(rob)
    line = ax.lines[0]
    np.testing.assert_allclose(line.get_ydata(), rob.radius(line.get_xdata()))
    assert ax.get_xlim()[1] == pytest.approx(1.25 * rob.zero_speed)
    marks = [ln for ln in ax.lines if ln.get_marker() == "o"]
    assert marks and marks[0].get_xdata()[0] == pytest.approx(rob.safe_speed)
    assert ax.get_xlabel().startswith("joint speed")
    plt.close(ax.figure)


def test_robust_radius_with_asymmetric_torque_limits(arm):
    """Asymmetric limits shift the polytope; the bound must still hold and be attained."""
    robot = arm.with_limits(tau_min=[-80.0, -20.0, -3.0], tau_max=[100.0, 30.0, 4.0])
    q = np.array([0.9, -1.2, 0.7])
    va = velocity_analysis(robot, q)
    rob = va.robustness
    rng = np.random.default_rng(18)
    for v in (1.0, 0.7 * rob.zero_speed):
        for qd in _unit(rng, 40, 3) * v:
            assert _direct_radius(robot, q, qd) >= rob.radius(v) - 1e-9
        assert _direct_radius(robot, q, rob.worst_qd(v)) == pytest.approx(rob.radius(v), abs=1e-8)
    sym = velocity_analysis(arm, q).robustness
    assert rob.stationary_radius != pytest.approx(sym.stationary_radius)
