"""Self-checks of the independent references in ``tests/_reference.py``.

The references are checked against hand-derived closed forms (pendulum,
textbook two-link arm), against structural identities derived by a different
route (composite-inertia mass matrix, Christoffel symbols, energy balance) and,
for zonotopes, against each other (hull facets vs. LP) and known shapes.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from numpy.typing import NDArray

from _reference import (
    PlanarChainLagrangian,
    brute_force_zonotope,
    derive_planar_chain,
    lp_directional,
    lp_distance,
    lp_nearest_point,
    lp_radius,
    zonotope_contains,
)

G0 = 9.81
SQRT2 = np.sqrt(2.0)
SQRT3 = np.sqrt(3.0)


def _random_state(rng: np.random.Generator, n: int) -> tuple[NDArray, NDArray, NDArray]:
    return rng.uniform(-np.pi, np.pi, n), rng.uniform(-3, 3, n), rng.uniform(-5, 5, n)


# ---------------------------------------------------------------------------
# Closed forms
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("payload", [0.0, 0.7])
def test_pendulum_closed_form(payload: float) -> None:
    m, ln = 1.3, 0.9
    arm = PlanarChainLagrangian([ln], [m], payload=payload, gravity=G0)
    rng = np.random.default_rng(0)
    for _ in range(5):
        q, qd, _ = _random_state(rng, 1)
        th, w = q[0], qd[0]
        np.testing.assert_allclose(arm.mass_matrix(q), [[m * ln**2 / 3 + payload * ln**2]])
        np.testing.assert_allclose(arm.coriolis(q, qd), [0.0], atol=1e-12)
        np.testing.assert_allclose(arm.gravity(q), [(m * ln / 2 + payload * ln) * G0 * np.cos(th)])
        np.testing.assert_allclose(arm.position(q), ln * np.array([np.cos(th), np.sin(th)]))
        np.testing.assert_allclose(arm.jacobian(q), ln * np.array([[-np.sin(th)], [np.cos(th)]]))
        np.testing.assert_allclose(
            arm.jdot_qdot(q, qd), -ln * w**2 * np.array([np.cos(th), np.sin(th)])
        )
        np.testing.assert_allclose(
            arm.kinetic_energy(q, qd), 0.5 * (m * ln**2 / 3 + payload * ln**2) * w**2
        )
        np.testing.assert_allclose(
            arm.potential_energy(q), (m * ln / 2 + payload * ln) * G0 * np.sin(th)
        )


def _two_link_textbook(
    q: NDArray, qd: NDArray, l1: float, l2: float, m1: float, m2: float, mp: float
) -> tuple[NDArray, NDArray, NDArray]:
    """Spong-style two-link M, C, G with uniform rods and a tip point mass.

    The payload is lumped into link 2: total mass ``m2 + mp``, COM distance
    ``lc2`` and inertia ``I2`` about that COM by the parallel-axis theorem.
    """
    lc1, i1 = l1 / 2, m1 * l1**2 / 12
    m2t = m2 + mp
    lc2 = (m2 * l2 / 2 + mp * l2) / m2t
    i2 = m2 * l2**2 / 12 + m2 * (l2 / 2 - lc2) ** 2 + mp * (l2 - lc2) ** 2
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    m11 = m1 * lc1**2 + i1 + m2t * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + i2
    m12 = m2t * (lc2**2 + l1 * lc2 * c2) + i2
    m22 = m2t * lc2**2 + i2
    M = np.array([[m11, m12], [m12, m22]])
    h = -m2t * l1 * lc2 * s2
    C = np.array([h * qd[1] ** 2 + 2 * h * qd[0] * qd[1], -h * qd[0] ** 2])
    c1, c12 = np.cos(q[0]), np.cos(q[0] + q[1])
    G = np.array([(m1 * lc1 + m2t * l1) * G0 * c1 + m2t * lc2 * G0 * c12, m2t * lc2 * G0 * c12])
    return M, C, G


@pytest.mark.parametrize("payload", [0.0, 0.45])
def test_two_link_textbook(payload: float) -> None:
    l1, l2, m1, m2 = 1.1, 0.7, 2.3, 1.4
    arm = PlanarChainLagrangian([l1, l2], [m1, m2], payload=payload, gravity=G0)
    rng = np.random.default_rng(1)
    for _ in range(8):
        q, qd, _ = _random_state(rng, 2)
        M, C, G = _two_link_textbook(q, qd, l1, l2, m1, m2, payload)
        np.testing.assert_allclose(arm.mass_matrix(q), M, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(arm.coriolis(q, qd), C, rtol=1e-11, atol=1e-11)
        np.testing.assert_allclose(arm.gravity(q), G, rtol=1e-12, atol=1e-12)
        th1, th12 = q[0], q[0] + q[1]
        np.testing.assert_allclose(
            arm.position(q),
            [l1 * np.cos(th1) + l2 * np.cos(th12), l1 * np.sin(th1) + l2 * np.sin(th12)],
        )
        J = np.array(
            [
                [-l1 * np.sin(th1) - l2 * np.sin(th12), -l2 * np.sin(th12)],
                [l1 * np.cos(th1) + l2 * np.cos(th12), l2 * np.cos(th12)],
            ]
        )
        np.testing.assert_allclose(arm.jacobian(q), J, atol=1e-12)
        w1, w12 = qd[0], qd[0] + qd[1]
        drift = -l1 * w1**2 * np.array([np.cos(th1), np.sin(th1)]) - l2 * w12**2 * np.array(
            [np.cos(th12), np.sin(th12)]
        )
        np.testing.assert_allclose(arm.jdot_qdot(q, qd), drift, atol=1e-11)


def test_upright_arm_has_zero_gravity_torque() -> None:
    arm = PlanarChainLagrangian([0.5, 0.4, 0.3], [1.0, 0.8, 0.5], payload=0.2)
    q = np.array([np.pi / 2, 0.0, 0.0])
    np.testing.assert_allclose(arm.gravity(q), 0.0, atol=1e-12)
    np.testing.assert_allclose(arm.position(q), [0.0, 1.2], atol=1e-12)
    # horizontal arm: holding torque at the base = sum of m g x_com
    q0 = np.zeros(3)
    base = G0 * (1.0 * 0.25 + 0.8 * 0.7 + 0.5 * 1.05 + 0.2 * 1.2)
    assert arm.gravity(q0)[0] == pytest.approx(base, rel=1e-12)


# ---------------------------------------------------------------------------
# Structural identities by independent routes (n = 3, 4, with payload)
# ---------------------------------------------------------------------------

CHAINS = [
    ([0.6, 0.5, 0.4], [1.5, 1.0, 0.6], 0.0),
    ([0.6, 0.5, 0.4], [1.5, 1.0, 0.6], 0.35),
    ([0.5, 0.45, 0.4, 0.3], [1.2, 1.0, 0.8, 0.5], 0.25),
]


def _composite_mass_matrix(lengths: list[float], masses: list[float], mp: float, q: NDArray):
    """``M = sum m Jv^T Jv + I Jw^T Jw`` with hand-written numeric Jacobians."""
    n = len(lengths)
    th = np.cumsum(q)
    M = np.zeros((n, n))

    def point_jac(i: int, frac: float) -> NDArray:
        # Jacobian of the point at fraction `frac` along link i.
        J = np.zeros((2, n))
        for j in range(i + 1):  # link j moves the point when any joint k <= j rotates
            r = lengths[j] * (frac if j == i else 1.0)
            J[:, : j + 1] += r * np.array([[-np.sin(th[j])], [np.cos(th[j])]])
        return J

    for i in range(n):
        Jv = point_jac(i, 0.5)
        Jw = np.zeros(n)
        Jw[: i + 1] = 1.0
        M += masses[i] * Jv.T @ Jv + masses[i] * lengths[i] ** 2 / 12 * np.outer(Jw, Jw)
    Jt = point_jac(n - 1, 1.0)
    M += mp * Jt.T @ Jt
    return M, Jt


@pytest.mark.parametrize("lengths,masses,payload", CHAINS)
def test_mass_matrix_composite_and_jacobian(lengths, masses, payload) -> None:
    arm = PlanarChainLagrangian(lengths, masses, payload=payload)
    rng = np.random.default_rng(2)
    for _ in range(5):
        q, _, _ = _random_state(rng, arm.n)
        M_ref, J_ref = _composite_mass_matrix(lengths, masses, payload, q)
        M = arm.mass_matrix(q)
        np.testing.assert_allclose(M, M_ref, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(M, M.T, atol=1e-13)
        assert np.all(np.linalg.eigvalsh(M) > 0)
        np.testing.assert_allclose(arm.jacobian(q), J_ref, atol=1e-12)


@pytest.mark.parametrize("lengths,masses,payload", CHAINS)
def test_christoffel_coriolis_gravity_and_drift(lengths, masses, payload) -> None:
    """C from Christoffel symbols of finite-differenced M; G = dV/dq; J-dot q-dot."""
    arm = PlanarChainLagrangian(lengths, masses, payload=payload)
    n, h = arm.n, 1e-6
    rng = np.random.default_rng(3)
    for _ in range(4):
        q, qd, _ = _random_state(rng, n)
        eye = np.eye(n)
        dM = np.array(  # dM[k] = dM/dq_k
            [(arm.mass_matrix(q + h * e) - arm.mass_matrix(q - h * e)) / (2 * h) for e in eye]
        )
        C_ref = np.einsum("kij,j,k->i", dM, qd, qd) - 0.5 * np.einsum("ijk,j,k->i", dM, qd, qd)
        np.testing.assert_allclose(arm.coriolis(q, qd), C_ref, rtol=1e-7, atol=1e-7)
        G_ref = [
            (arm.potential_energy(q + h * e) - arm.potential_energy(q - h * e)) / (2 * h)
            for e in eye
        ]
        np.testing.assert_allclose(arm.gravity(q), G_ref, rtol=1e-7, atol=1e-7)
        J_ref = np.array(
            [(arm.position(q + h * e) - arm.position(q - h * e)) / (2 * h) for e in eye]
        ).T
        np.testing.assert_allclose(arm.jacobian(q), J_ref, rtol=1e-7, atol=1e-8)
        # second-order trajectory: x(q + qd t) has second derivative Jdot qd at t=0
        hh = 1e-4
        x2 = (arm.position(q + hh * qd) - 2 * arm.position(q) + arm.position(q - hh * qd)) / hh**2
        np.testing.assert_allclose(arm.jdot_qdot(q, qd), x2, rtol=1e-5, atol=1e-5)
        T_ref = 0.5 * qd @ arm.mass_matrix(q) @ qd
        assert arm.kinetic_energy(q, qd) == pytest.approx(T_ref, rel=1e-12)


def _energy_rate_fd(arm: PlanarChainLagrangian, q, qd, qdd, h: float = 1e-5) -> float:
    """dE/dt along q(t) = q + qd t + qdd t^2/2 by central differences."""

    def energy(t: float) -> float:
        return arm.total_energy(q + qd * t + 0.5 * qdd * t**2, qd + qdd * t)

    return (energy(h) - energy(-h)) / (2 * h)


@pytest.mark.parametrize("lengths,masses,payload", [([0.8], [1.0], 0.3), *CHAINS])
def test_energy_balance(lengths, masses, payload) -> None:
    """Power input qd . (M qdd + C + G) equals the rate of total energy."""
    arm = PlanarChainLagrangian(lengths, masses, payload=payload)
    rng = np.random.default_rng(4)
    for _ in range(6):
        q, qd, qdd = _random_state(rng, arm.n)
        power = qd @ arm.inverse_dynamics(q, qd, qdd)
        assert power == pytest.approx(_energy_rate_fd(arm, q, qd, qdd), rel=1e-7, abs=1e-7)


def test_energy_balance_detects_wrong_coriolis() -> None:
    """The energy check is discriminating: halving C breaks it."""
    arm = PlanarChainLagrangian(*CHAINS[1][:2], payload=CHAINS[1][2])
    q, qd, qdd = _random_state(np.random.default_rng(5), arm.n)
    wrong = qd @ (arm.mass_matrix(q) @ qdd + 0.5 * arm.coriolis(q, qd) + arm.gravity(q))
    assert abs(wrong - _energy_rate_fd(arm, q, qd, qdd)) > 1e-3


def test_derivation_is_cached() -> None:
    a = PlanarChainLagrangian([1.0, 1.0], [1.0, 1.0])
    b = PlanarChainLagrangian([2.0, 0.5], [3.0, 0.1])
    c = PlanarChainLagrangian([2.0, 0.5], [3.0, 0.1], payload=1.0)
    assert a.symbolic is b.symbolic is derive_planar_chain(2, False)
    assert c.symbolic is not a.symbolic


def test_bad_shapes_raise() -> None:
    arm = PlanarChainLagrangian([1.0, 1.0], [1.0, 1.0])
    with pytest.raises(ValueError):
        arm.mass_matrix(np.zeros(3))
    with pytest.raises(ValueError):
        PlanarChainLagrangian([1.0], [1.0, 2.0])


# ---------------------------------------------------------------------------
# Zonotopes: known shapes
# ---------------------------------------------------------------------------


def test_square_and_cube() -> None:
    I2, I3 = np.eye(2), np.eye(3)
    assert lp_radius(I2) == pytest.approx(1.0)
    assert lp_radius(I3) == pytest.approx(1.0)
    assert lp_directional(I2, None, [1, 0]) == pytest.approx(1.0)
    assert lp_directional(I2, None, [0, -3]) == pytest.approx(1.0)
    assert lp_directional(I2, None, [1, 1]) == pytest.approx(SQRT2)
    assert lp_directional(I3, None, [0, 0, 1]) == pytest.approx(1.0)
    assert lp_directional(I3, None, [1, 1, 1]) == pytest.approx(SQRT3)
    V, N, d = brute_force_zonotope(I2)
    assert V.shape == (4, 2) and N.shape == (4, 2)
    np.testing.assert_allclose(d, 1.0)
    V, N, d = brute_force_zonotope(I3)
    assert V.shape == (8, 3) and N.shape == (6, 3)
    np.testing.assert_allclose(d, 1.0)
    expected = np.vstack([np.eye(3), -np.eye(3)])
    np.testing.assert_allclose(N[np.lexsort(N.T)], expected[np.lexsort(expected.T)], atol=1e-12)
    assert lp_distance(I2, None, [2, 0]) == pytest.approx(1.0)
    assert lp_distance(I2, None, [2, 2]) == pytest.approx(SQRT2)
    assert lp_distance(I2, None, [0.3, -0.9]) == 0.0
    assert lp_distance(I3, None, [2, 2, 2]) == pytest.approx(SQRT3)


def test_shifted_square_origin_outside_and_negative_t() -> None:
    I2 = np.eye(2)
    c = np.array([0.5, 0.0])
    assert lp_radius(I2, c) == pytest.approx(0.5)
    assert lp_directional(I2, c, [1, 0]) == pytest.approx(1.5)
    assert lp_directional(I2, c, [-1, 0]) == pytest.approx(0.5)
    c = np.array([3.0, 0.0])  # square [2, 4] x [-1, 1]
    assert lp_radius(I2, c) == 0.0
    assert lp_directional(I2, c, [1, 0]) == pytest.approx(4.0)
    assert lp_directional(I2, c, [-1, 0]) == pytest.approx(-2.0)
    assert lp_directional(I2, c, [0, 1]) is None
    assert lp_distance(I2, c, [0, 0]) == pytest.approx(2.0)


def test_asymmetric_box_bounds() -> None:
    I2 = np.eye(2)
    # box [0, 2]^2: origin on the boundary
    assert lp_radius(I2, lo=0.0, hi=2.0) == pytest.approx(0.0, abs=1e-12)
    assert lp_directional(I2, None, [1, 1], lo=0.0, hi=2.0) == pytest.approx(2 * SQRT2)
    assert lp_directional(I2, None, [-1, 0], lo=0.0, hi=2.0) == pytest.approx(0.0, abs=1e-9)
    lo, hi = np.array([-0.5, -2.0]), np.array([1.0, 0.25])
    assert lp_radius(I2, lo=lo, hi=hi) == pytest.approx(0.25)
    assert lp_directional(I2, None, [0, -1], lo=lo, hi=hi) == pytest.approx(2.0)


def test_parallel_generators_drop_non_extreme_corners() -> None:
    A = np.array([[1.0, 1.0, 0.0], [0.0, 0.0, 1.0]])  # rectangle [-2,2] x [-1,1]
    V, N, d = brute_force_zonotope(A)
    assert V.shape == (4, 2)
    assert N.shape == (4, 2)
    np.testing.assert_allclose(np.sort(np.abs(V[:, 0])), [2, 2, 2, 2])
    np.testing.assert_allclose(np.sort(d), [1, 1, 2, 2])


def test_degenerate_zonotope_raises() -> None:
    with pytest.raises(ValueError):
        brute_force_zonotope(np.array([[1.0, 2.0], [2.0, 4.0]]))
    with pytest.raises(ValueError):
        brute_force_zonotope(np.eye(2), lo=[-1, 0], hi=[1, 0])


# ---------------------------------------------------------------------------
# Zonotopes: random cross-checks
# ---------------------------------------------------------------------------


def _hull_interval(N: NDArray, d: NDArray, u: NDArray) -> tuple[float, float] | None:
    """``{t : N (t u) <= d}`` as an interval, or None if empty."""
    s = N @ u
    tol = 1e-12
    if np.any((np.abs(s) <= tol) & (d < -1e-10)):
        return None
    t_hi = np.min(d[s > tol] / s[s > tol])
    t_lo = np.max(d[s < -tol] / s[s < -tol])
    if t_lo > t_hi + 1e-10:
        return None
    return float(t_lo), float(t_hi)


def _random_zonotope(rng: np.random.Generator, m: int):
    n = int(rng.integers(m, m + 4))
    A = rng.normal(size=(m, n))
    center = rng.normal(scale=0.8, size=m)
    lo = -rng.uniform(0.2, 1.5, n)
    hi = rng.uniform(0.2, 1.5, n)
    return A, center, lo, hi


@pytest.mark.parametrize("m", [2, 3])
def test_random_hull_structure(m: int) -> None:
    rng = np.random.default_rng(10 + m)
    for _ in range(15):
        A, c, lo, hi = _random_zonotope(rng, m)
        n = A.shape[1]
        V, N, d = brute_force_zonotope(A, c, lo=lo, hi=hi)
        np.testing.assert_allclose(np.linalg.norm(N, axis=1), 1.0)
        corners = np.array(list(itertools.product(*zip(lo, hi, strict=True)))) @ A.T + c
        assert np.all(corners @ N.T <= d + 1e-9)
        # generic generators: 2n vertices / 2n edges in 2-D, n(n-1) facets in 3-D
        if m == 2:
            assert V.shape == (2 * n, 2) and N.shape == (2 * n, 2)
            x, y = V[:, 0], V[:, 1]
            area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
            assert area > 0  # counter-clockwise
            # area of a 2-D zonotope = sum over generator pairs |det|
            W = A * (hi - lo)
            pairs = itertools.combinations(range(n), 2)
            ref = sum(abs(np.linalg.det(W[:, [i, j]])) for i, j in pairs)
            assert area == pytest.approx(ref, rel=1e-10)
        else:
            assert N.shape == (n * (n - 1), 3)
            assert V.shape[0] == n * (n - 1) + 2  # Euler: V - E + F = 2, E = V + F - 2
        # no duplicated facet planes
        for i, j in itertools.combinations(range(len(d)), 2):
            assert np.linalg.norm(N[i] - N[j]) > 1e-6


@pytest.mark.parametrize("m", [2, 3])
def test_random_directional_hull_vs_lp(m: int) -> None:
    rng = np.random.default_rng(20 + m)
    n_none = 0
    for _ in range(15):
        A, c, lo, hi = _random_zonotope(rng, m)
        c = c * rng.choice([1.0, 4.0])  # sometimes push the origin outside
        _, N, d = brute_force_zonotope(A, c, lo=lo, hi=hi)
        for _ in range(6):
            u = rng.normal(size=m)
            u /= np.linalg.norm(u)
            t = lp_directional(A, c, 2.5 * u, lo=lo, hi=hi)  # scaling must not matter
            ref = _hull_interval(N, d, u)
            if ref is None:
                assert t is None
                n_none += 1
            else:
                assert t is not None
                assert t == pytest.approx(ref[1], rel=1e-7, abs=1e-7)
                assert zonotope_contains(A, c, (t - 1e-6) * u, lo=lo, hi=hi) or ref[0] > t - 1e-6
                assert not zonotope_contains(A, c, (t + 1e-5) * u, lo=lo, hi=hi)
    assert n_none > 0  # the infeasible branch was exercised


@pytest.mark.parametrize("m", [2, 3])
def test_random_radius(m: int) -> None:
    rng = np.random.default_rng(30 + m)
    for _ in range(12):
        A, c, lo, hi = _random_zonotope(rng, m)
        r = lp_radius(A, c, lo=lo, hi=hi)
        _, N, d = brute_force_zonotope(A, c, lo=lo, hi=hi)
        if r > 0:
            k = int(np.argmin(d))
            # along the closest facet normal the boundary is exactly at r
            assert lp_directional(A, c, N[k], lo=lo, hi=hi) == pytest.approx(r, rel=1e-7)
            for _ in range(10):
                u = rng.normal(size=m)
                assert lp_directional(A, c, u, lo=lo, hi=hi) >= r - 1e-9
            assert zonotope_contains(A, c, 0.999 * r * N[k], lo=lo, hi=hi)
            assert not zonotope_contains(A, c, 1.001 * r * N[k], lo=lo, hi=hi)
        else:
            assert not zonotope_contains(A, c, np.zeros(m), lo=lo, hi=hi) or np.min(d) < 1e-9


@pytest.mark.parametrize("m", [2, 3])
def test_random_distance(m: int) -> None:
    rng = np.random.default_rng(40 + m)
    for _ in range(10):
        A, c, lo, hi = _random_zonotope(rng, m)
        V, N, d = brute_force_zonotope(A, c, lo=lo, hi=hi)
        for _ in range(4):
            p = rng.normal(scale=4.0, size=m)
            dist, y = lp_nearest_point(A, c, p, lo=lo, hi=hi)
            assert dist == pytest.approx(lp_distance(A, c, p, lo=lo, hi=hi))
            if dist == 0.0:
                assert np.all(N @ p <= d + 1e-9)
                continue
            assert np.max(N @ p - d) > 0  # outside per the hull
            assert dist == pytest.approx(np.linalg.norm(p - y))
            # y is in the zonotope and p - y is in its normal cone at y
            assert np.all(N @ y <= d + 1e-9)
            assert np.all((V - y) @ (p - y) <= 1e-9 * (1 + dist))
            # bounds: facet separation <= dist <= nearest vertex
            assert np.max(N @ p - d) <= dist + 1e-12
            assert dist <= np.min(np.linalg.norm(V - p, axis=1)) + 1e-12
            # L-BFGS-B fallback agrees
            dist2, _ = lp_nearest_point(A, c, p, lo=lo, hi=hi, max_enumeration=0)
            assert dist2 == pytest.approx(dist, rel=1e-6, abs=1e-8)
