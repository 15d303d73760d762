"""analyze() is the composition of the public building blocks, bit for bit.

analyze() validates once at the boundary and then runs a private kernel
(dynmanip.analysis._analysis) that skips the re-validation, shares one SVD
call and the column norms, and calls numpy's LAPACK gufuncs directly
(dynmanip._linalg).  These tests hold that fast path to the public functions
it replaces -- with exact equality, because it does the same arithmetic -- and
check that the boundary still rejects bad inputs with the same errors.
"""

from __future__ import annotations

import importlib
import warnings

import numpy as np
import pytest

from dynmanip.analysis import analyze, analyze_terms
from dynmanip.capability import acceleration_polytope, acceleration_radius, signed_margin
from dynmanip.dynamics import (
    _check_positive_definite,
    _check_symmetric,
    dynamics_terms,
    gravity_bias,
    velocity_bias,
)
from dynmanip.ellipsoid import dynamic_manipulability_ellipsoid, kinematic_ellipsoid
from dynmanip.robot import chiacchio3, load_robot, planar_chain

linalg = importlib.import_module("dynmanip._linalg")


@pytest.fixture(scope="module")
def robots():
    panda = load_robot("panda")
    return {
        "chiacchio3": chiacchio3(),
        "panda": panda,
        "panda-asym": panda.with_limits(tau_min=-panda.tau_max, tau_max=0.5 * panda.tau_max),
        "planar5-asym": planar_chain(
            [1.0, 0.5, 0.4, 0.3, 0.2],
            [2.0, 1.0, 1.0, 0.5, 0.3],
            tau_min=[-50, -20, -10, -5, -2],
            tau_max=[40, 25, 8, 6, 1],
        ),
        "one-joint": planar_chain([1.0], [2.0], tau_limits=[5.0]),
    }


def _states(robot, count, seed):
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(robot.q_min), robot.q_min, -np.pi)
    hi = np.where(np.isfinite(robot.q_max), robot.q_max, np.pi)
    out = [
        (rng.uniform(lo, hi), rng.normal(size=robot.n) * rng.uniform(0, 3)) for _ in range(count)
    ]
    return out + [(np.zeros(robot.n), np.zeros(robot.n))]  # a singular posture at rest


def _same_ellipsoid(a, b):
    for name in ("center", "axes", "radii"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


@pytest.mark.parametrize("name", ["chiacchio3", "panda", "panda-asym", "planar5-asym", "one-joint"])
def test_analyze_equals_the_public_building_blocks(robots, name):
    robot = robots[name]
    lo, hi = robot.tau_min, robot.tau_max
    for q, qd in _states(robot, 12, seed=len(name)):
        a = analyze(robot, q, qd)
        t = dynamics_terms(robot, q, qd)
        for field in ("q", "qd", "M", "C", "G", "J", "jdot_qdot", "x"):
            np.testing.assert_array_equal(getattr(a.terms, field), getattr(t, field))
        x_vel = velocity_bias(t.J, t.M, t.C, t.jdot_qdot)
        x_grav = gravity_bias(t.J, t.M, t.G)
        np.testing.assert_array_equal(a.x_vel, x_vel)
        np.testing.assert_array_equal(a.x_grav, x_grav)
        np.testing.assert_array_equal(a.x_bias, x_vel + x_grav)
        P = acceleration_polytope(t.J, t.M, tau_min=lo, tau_max=hi, x_bias=x_vel + x_grav)
        assert type(a.polytope) is type(P) and a.polytope.rank == P.rank
        for field in ("center", "generators", "vertices", "normals", "offsets"):
            np.testing.assert_array_equal(getattr(a.polytope, field), getattr(P, field))
        assert [f.tolist() for f in a.polytope.faces] == [f.tolist() for f in P.faces]
        ell = dict(tau_min=lo, tau_max=hi)
        _same_ellipsoid(
            a.ellipsoid, dynamic_manipulability_ellipsoid(t.J, t.M, **ell, x_bias=x_vel + x_grav)
        )
        _same_ellipsoid(
            a.ellipsoid_gravity_only,
            dynamic_manipulability_ellipsoid(t.J, t.M, **ell, x_bias=x_grav),
        )
        _same_ellipsoid(a.kinematic_ellipsoid, kinematic_ellipsoid(t.J))
        assert a.margin == signed_margin(P)
        assert a.radius == acceleration_radius(P)


def test_analyze_terms_is_the_same_kernel(robots):
    robot = robots["panda"]
    d = np.array([0.0, -1.0, 0.5])
    for q, qd in _states(robot, 5, seed=3):
        a = analyze(robot, q, qd, direction=d)
        b = analyze_terms(
            dynamics_terms(robot, q, qd),
            tau_min=robot.tau_min.tolist(),
            tau_max=robot.tau_max.tolist(),
            direction=d,
            robot=robot.name,
        )
        assert a.to_dict() == b.to_dict()


class _DuckRobot:
    """The Robot methods analyze() needs, and nothing private."""

    def __init__(self, robot, broken=None):
        self._robot, self._broken = robot, broken
        self.name, self.n, self.m = robot.name, robot.n, robot.m
        self.tau_min, self.tau_max = robot.tau_min, robot.tau_max

    def _value(self, name, value):
        return np.full_like(value, np.inf) if name == self._broken else value

    def mass_matrix(self, q):
        return self._value("M", self._robot.mass_matrix(q))

    def coriolis(self, q, qd):
        return self._robot.coriolis(q, qd)

    def gravity_torque(self, q):
        return self._value("G", self._robot.gravity_torque(q))

    def jacobian(self, q):
        return self._value("J", self._robot.jacobian(q))

    def jdot_qdot(self, q, qd):
        return self._robot.jdot_qdot(q, qd)

    def position(self, q):
        return self._robot.position(q)


def test_any_object_with_the_robot_methods_gives_the_same_analysis(arm):
    q, qd = np.array([0.3, -1.2, 0.4]), np.array([1.0, -0.5, 2.0])
    assert analyze(_DuckRobot(arm), q, qd).to_dict() == analyze(arm, q, qd).to_dict()


@pytest.mark.parametrize("broken", ["M", "J", "G"])
def test_non_finite_terms_are_named(arm, monkeypatch, broken):
    q, qd = np.array([0.3, -1.2, 0.4]), np.array([1.0, -0.5, 2.0])
    match = f"{broken} must contain only finite numbers"
    with pytest.raises(ValueError, match=match):
        analyze(_DuckRobot(arm, broken), q, qd)
    # a Robot: the cheap finiteness test fails, the full checks name the argument
    fused = type(arm)._state_terms
    index = {"M": 0, "G": 2, "J": 3}[broken]

    def poisoned(q, qd):
        terms = list(fused(arm, q, qd))
        terms[index] = np.full_like(terms[index], np.inf)
        return tuple(terms)

    monkeypatch.setattr(arm, "_state_terms", poisoned)
    with pytest.raises(ValueError, match=match):
        analyze(arm, q, qd)


@pytest.mark.parametrize(
    "lo, hi, match",
    [
        ([-100.0, -30.0, -4.0], [100.0, np.inf, 4.0], "tau_max must contain only finite"),
        ([-100.0, np.nan, -4.0], [100.0, 30.0, 4.0], "tau_min must contain only finite"),
        ([100.0, -30.0, -4.0], [-100.0, 30.0, 4.0], "tau_max must exceed tau_min"),
        ([-100.0, -30.0], [100.0, 30.0], "tau_min must have 3 entries"),
    ],
)
def test_robot_limits_are_checked_at_the_boundary(lo, hi, match):
    robot = chiacchio3()
    robot.tau_min, robot.tau_max = np.array(lo), np.array(hi)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy warning on the way to the error
        with pytest.raises(ValueError, match=match):
            analyze(robot, [0.1, 0.2, 0.3], [1.0, 1.0, 1.0])


def test_robot_limits_as_lists_are_accepted(arm):
    robot = chiacchio3()
    robot.tau_min, robot.tau_max = [-100, -30, -4], [100, 30, 4]
    q, qd = [0.1, 0.2, 0.3], [1.0, 1.0, 1.0]
    assert analyze(robot, q, qd).to_dict() == analyze(arm, q, qd).to_dict()


def test_linalg_helpers_equal_numpy_linalg(rng):
    for m, n in [(1, 1), (2, 1), (2, 3), (3, 3), (3, 7), (1, 6)]:
        A = rng.normal(size=(m, n))
        B = rng.normal(size=(n, n))
        M = B @ B.T + n * np.eye(n)
        want = np.linalg.svd(A)
        got = linalg.svd(A)
        np.testing.assert_array_equal(got[0], want[0])
        np.testing.assert_array_equal(got[1], want[1])
        stacked = linalg.svd(np.stack([A, 2.0 * A]))
        np.testing.assert_array_equal(stacked[0][0], want[0])
        np.testing.assert_array_equal(stacked[1][1], np.linalg.svd(2.0 * A)[1])
        assert linalg.cholesky_diagonal(M) == np.linalg.cholesky(M).diagonal().tolist()
        np.testing.assert_array_equal(linalg.solve(M, A.T), np.linalg.solve(M, A.T))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert linalg.cholesky_diagonal(np.array([[1.0, 2.0], [2.0, 1.0]])) is None


def test_mass_matrix_checks_keep_their_thresholds(rng):
    for _ in range(200):
        B = rng.normal(size=(4, 4))
        M = B @ B.T * 10.0 ** rng.integers(-3, 4)
        M[0, 1] += rng.choice([0.5, 0.99, 1.01, 2.0]) * 1e-9 * max(1.0, np.abs(M).max())
        symmetric = np.allclose(M, M.T, rtol=0.0, atol=1e-9 * max(1.0, np.abs(M).max()))
        if symmetric:
            _check_symmetric(M)
        else:
            with pytest.raises(ValueError, match="M must be symmetric"):
                _check_symmetric(M)
    # positive definite, with the Cholesky diagonal spread just inside / outside 1e7
    for spread, ok in [(0.9e7, True), (1.1e7, False)]:
        _check_positive_definite(np.diag([1.0, 1.0]))
        M = np.diag([1.0, spread**-2.0])
        if ok:
            _check_positive_definite(M)
        else:
            with pytest.raises(ValueError, match="M must be positive definite"):
                _check_positive_definite(M)
    with pytest.raises(ValueError, match="M must be positive definite"):
        _check_positive_definite(np.array([[1.0, 2.0], [2.0, 1.0]]))


@pytest.mark.parametrize("eps", [1e-2, 1e-4, 1e-6, 3e-7, 1e-7, 3e-8])
def test_zonohedron_vertex_gap_bound_implies_the_gram_test(eps):
    """The loop-free zonohedron skips its Gram-form vertex-gap test when a cheap
    bound proves it passes; whenever it returns, that test must pass, and the
    result must be the looping code's.  A short generator (eps times the
    largest) puts vertices 2 |h| apart: below about 1e-6 the Gram-form test is
    what sends the state to the looping code."""
    zmod = importlib.import_module("dynmanip.zonotope")
    rng = np.random.default_rng(int(-np.log10(eps) * 10))
    returned = 0
    for _ in range(30):
        k = int(rng.integers(3, 8))
        G = rng.normal(size=(3, k)) * rng.uniform(0.1, 100.0)
        G[:, int(rng.integers(k))] *= eps
        tol = zmod.RANK_RTOL * zmod._scale(G)
        fast = zmod._zonohedron_generic(G, tol)
        if fast is None:
            continue
        returned += 1
        V = fast[0]
        sq = np.einsum("ij,ij->i", V, V)
        gap2 = sq[:, None] + sq[None, :] - 2.0 * (V @ V.T)
        np.fill_diagonal(gap2, np.inf)
        merge_tol = max(tol, 1e-12) * 10
        assert gap2.min() > 3 * (2 * merge_tol) ** 2 + 1e-12 * sq.max()
        slow = zmod._zonohedron(G, tol)
        for a, b in zip(fast[:3], slow[:3]):
            np.testing.assert_allclose(a, b, atol=1e-12 * zmod._scale(G), rtol=0)
        assert [f.tolist() for f in fast[3]] == [f.tolist() for f in slow[3]]
    if eps >= 1e-4:
        assert returned >= 20  # the loop-free path is taken for these
