"""analyze() is the composition of the public building blocks.

analyze() checks its input once and runs the capability kernel
(dynmanip.analysis._kernel.evaluate) on a stack of one state; analyze_batch()
runs the same kernel on chunks.  These tests hold the kernel to the public
functions it composes and check what the boundary rejects and how it says so.
The numpy kernel (``evaluate_general``, every task) calls the same arithmetic,
so it must agree exactly; the compiled common case of 3-D tasks
(``dynmanip.analysis._compiled``) must agree to round-off.
"""

from __future__ import annotations

import importlib
import warnings

import numpy as np
import pytest

from dynmanip.analysis import analyze, analyze_batch, analyze_terms
from dynmanip.capability import acceleration_polytope, acceleration_radius, signed_margin
from dynmanip.dynamics import dynamics_terms, gravity_bias, velocity_bias
from dynmanip.ellipsoid import dynamic_manipulability_ellipsoid, kinematic_ellipsoid
from dynmanip.robot import RobotModel, chiacchio3, load_robot, planar_chain

kernel = importlib.import_module("dynmanip.analysis._kernel")
linalg = importlib.import_module("dynmanip._linalg")
validation = importlib.import_module("dynmanip._validation")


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


def _same(actual, desired, exact, name="", scale=None):
    """Equal, or (``exact`` False) equal to round-off: 1e-12 of ``scale`` (default the largest
    entry); facet normals of nearly parallel generators carry 1e-16 / sin of their angle."""
    if exact:
        np.testing.assert_array_equal(actual, desired, err_msg=name)
        return
    desired = np.asarray(desired)
    scale = max(1.0, float(np.abs(desired).max(initial=0.0))) if scale is None else scale
    np.testing.assert_allclose(actual, desired, rtol=0, atol=1e-12 * scale, err_msg=name)


def _same_ellipsoid(a, b, exact, center_ulps=0):
    for name in ("axes", "radii"):
        _same(getattr(a, name), getattr(b, name), exact, name)
    scale = max(1.0, np.abs(b.center).max())
    tol = center_ulps * 2.3e-16 * scale if exact else 1e-12 * scale
    np.testing.assert_allclose(a.center, b.center, rtol=0, atol=tol)


@pytest.fixture(params=["compiled", "numpy"])
def which_kernel(request, monkeypatch):
    """Run with the compiled common case (where it applies), or with the numpy kernel only."""
    if request.param == "numpy":
        monkeypatch.setattr(kernel, "compiled_kernel", lambda states=0: None)
    elif kernel.load_compiled() is None:
        pytest.skip("numba is not importable here: the numpy kernel runs every state")
    return request.param


@pytest.mark.parametrize("name", ["chiacchio3", "panda", "panda-asym", "planar5-asym", "one-joint"])
def test_analyze_equals_the_public_building_blocks(robots, name, which_kernel):
    robot = robots[name]
    exact = which_kernel == "numpy" or robot.m != 3  # the compiled case is for 3-D tasks
    lo, hi = robot.tau_min, robot.tau_max
    for q, qd in _states(robot, 12, seed=len(name)):
        a = analyze(robot, q, qd)
        t = dynamics_terms(robot, q, qd)
        for field in ("q", "qd", "M", "C", "G", "J", "jdot_qdot", "x"):
            np.testing.assert_array_equal(getattr(a.terms, field), getattr(t, field))
        x_vel = velocity_bias(t.J, t.M, t.C, t.jdot_qdot)
        x_grav = gravity_bias(t.J, t.M, t.G)
        _same(a.x_vel, x_vel, exact, "x_vel")
        _same(a.x_grav, x_grav, exact, "x_grav")
        _same(a.x_bias, x_vel + x_grav, exact, "x_bias")
        P = acceleration_polytope(t.J, t.M, tau_min=lo, tau_max=hi, x_bias=x_vel + x_grav)
        assert type(a.polytope) is type(P) and a.polytope.rank == P.rank
        for field in ("center", "generators", "vertices", "normals"):
            _same(getattr(a.polytope, field), getattr(P, field), exact, field)
        _same(a.polytope.offsets, P.offsets, exact, "offsets", scale=np.abs(P.offsets).max())
        assert [f.tolist() for f in a.polytope.faces] == [f.tolist() for f in P.faces]
        ell = dict(tau_min=lo, tau_max=hi)
        _same_ellipsoid(
            a.ellipsoid,
            dynamic_manipulability_ellipsoid(t.J, t.M, **ell, x_bias=x_vel + x_grav),
            exact,
        )
        # analyze() moves the centre back by x_vel instead of building it again from x_grav
        _same_ellipsoid(
            a.ellipsoid_gravity_only,
            dynamic_manipulability_ellipsoid(t.J, t.M, **ell, x_bias=x_grav),
            exact,
            center_ulps=4,
        )
        _same_ellipsoid(a.kinematic_ellipsoid, kinematic_ellipsoid(t.J), True)
        # outside the polytope the kernel's distance is in closed form, signed_margin's a
        # bounded least-squares solve: equal to round-off
        scale = max(1.0, abs(a.margin))
        assert a.margin == pytest.approx(signed_margin(P), rel=1e-13, abs=1e-13 * scale)
        assert a.radius == pytest.approx(acceleration_radius(P), rel=1e-13, abs=1e-13 * scale)


@pytest.mark.parametrize("name", ["chiacchio3", "panda-asym", "one-joint"])
def test_analyze_batch_rows_are_analyze(robots, name):
    """One kernel: row i of the batch is analyze() at state i (same arithmetic, stacked)."""
    robot = robots[name]
    states = _states(robot, 9, seed=7)
    Q, QD = np.array([s[0] for s in states]), np.array([s[1] for s in states])
    batch = analyze_batch(robot, Q, QD, direction=np.ones(robot.m), polytopes=True)
    for i, (q, qd) in enumerate(states):
        a = analyze(robot, q, qd, direction=np.ones(robot.m))
        np.testing.assert_allclose(batch.x_bias[i], a.x_bias, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(batch.center[i], a.polytope.center, rtol=1e-12, atol=1e-12)
        scale = max(1.0, abs(a.margin))
        assert batch.margin[i] == pytest.approx(a.margin, rel=1e-12, abs=1e-12 * scale)
        assert batch.rank[i] == a.polytope.rank
        want = a.directional.max
        got = batch.directional[i]
        assert (want is None and np.isnan(got)) or got == pytest.approx(want, rel=1e-12)
        P = batch.polytopes.item(i)
        np.testing.assert_allclose(P.vertices, a.polytope.vertices, rtol=1e-12, atol=1e-9)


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
            task_axes=robot.task_axes,
            actuators=robot.actuators,  # the URDF's speed limits flag the same states
        )
        assert a.to_dict() == b.to_dict()


class _OwnModel:
    """A robot model of one's own: the RobotModel protocol, delegating to a Robot.

    ``broken`` names a term to replace by infinities at the states with
    ``q[0] == Q0[0]``; ``tau_min``/``tau_max`` may be anything a user writes there.
    """

    def __init__(self, robot, broken=None, tau_min=None, tau_max=None):
        self._robot, self._broken = robot, broken
        self.name, self.n, self.m = robot.name, robot.n, robot.m
        self.task_axes = robot.task_axes
        self.q_min, self.q_max = robot.q_min, robot.q_max
        self.tau_min = robot.tau_min if tau_min is None else tau_min
        self.tau_max = robot.tau_max if tau_max is None else tau_max

    def batch_terms(self, Q, QD=None, *, check_input=True):
        terms = self._robot.batch_terms(Q, QD, check_input=check_input)
        if self._broken is None:
            return terms
        bad = getattr(terms, self._broken).copy()
        bad[np.asarray(Q)[:, 0] == Q0[0]] = np.inf
        return terms.replace(**{self._broken: bad})

    def position(self, q):
        return self._robot.position(q)

    def jacobian(self, q):
        return self._robot.jacobian(q)


Q0, QD0 = np.array([0.3, -1.2, 0.4]), np.array([1.0, -0.5, 2.0])


def test_a_model_of_ones_own_gives_the_same_analysis(arm):
    own = _OwnModel(arm)
    assert isinstance(own, RobotModel)
    assert analyze(own, Q0, QD0).to_dict() == analyze(arm, Q0, QD0).to_dict()
    lists = _OwnModel(arm, tau_min=arm.tau_min.tolist(), tau_max=arm.tau_max.tolist())
    assert analyze(lists, Q0, QD0).to_dict() == analyze(arm, Q0, QD0).to_dict()


@pytest.mark.parametrize(
    "broken, match",
    [
        ("M", r"M is not finite at q = \[0.3, -1.2, 0.4\]"),
        ("J", r"J is not finite at q = "),
        ("G", "gravity is too large"),
        ("C", r"qd is too large: the velocity terms C and J_dot qd overflow at qd = \[1.0"),
        ("jdot_qdot", "qd is too large"),
    ],
)
def test_non_finite_terms_are_named(arm, broken, match):
    own = _OwnModel(arm, broken)
    with pytest.raises(ValueError, match=match):
        analyze(own, Q0, QD0)
    fine = Q0 + [0.5, 0.0, 0.0]
    for chunk_size in (1, 2):  # the batch names the state by its row, whatever the chunks
        with pytest.raises(ValueError, match="state 1: " + match):
            analyze_batch(own, [fine, Q0], [QD0, QD0], chunk_size=chunk_size)


@pytest.mark.parametrize(
    "lo, hi, match",
    [
        ([-100.0, -30.0, -4.0], [100.0, np.inf, 4.0], "tau_max must contain only finite"),
        ([-100.0, np.nan, -4.0], [100.0, 30.0, 4.0], "tau_min must contain only finite"),
        ([100.0, -30.0, -4.0], [-100.0, 30.0, 4.0], "tau_max must exceed tau_min"),
        ([-100.0, -30.0], [100.0, 30.0], "tau_min must have 3 entries"),
    ],
)
def test_limits_of_a_model_are_checked_at_the_boundary(arm, lo, hi, match):
    own = _OwnModel(arm, tau_min=np.array(lo), tau_max=np.array(hi))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy warning on the way to the error
        with pytest.raises(ValueError, match=match):
            analyze(own, Q0, QD0)
        with pytest.raises(ValueError, match=match):
            analyze_batch(own, [Q0], [QD0])


def test_a_robots_limits_are_read_only(arm):
    """A Robot checked its limits when it was built; they cannot be changed behind its back."""
    with pytest.raises(AttributeError):
        arm.tau_min = np.zeros(3)
    with pytest.raises(ValueError, match="read-only"):
        arm.tau_max[0] = -1.0
    wider = arm.with_limits(tau_limits=2 * arm.tau_max)
    np.testing.assert_array_equal(wider.tau_max, 2 * arm.tau_max)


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
        diag = linalg.cholesky_diagonal(np.stack([M, 3.0 * M]))
        np.testing.assert_array_equal(diag[0], np.linalg.cholesky(M).diagonal())
        np.testing.assert_array_equal(diag[1], np.linalg.cholesky(3.0 * M).diagonal())
        np.testing.assert_array_equal(linalg.solve(M, A.T), np.linalg.solve(M, A.T))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        indefinite = np.array([[[1.0, 0.0], [0.0, 1.0]], [[1.0, 2.0], [2.0, 1.0]]])
        diag = linalg.cholesky_diagonal(indefinite)
    np.testing.assert_array_equal(diag[0], [1.0, 1.0])
    assert np.isnan(diag[1]).all()


def test_left_singular_is_the_svd_up_to_column_signs(rng):
    """The fast factorization (of the transpose) keeps U and s; rank-deficient rows exactly."""
    for m, n in [(1, 1), (2, 1), (2, 3), (3, 3), (3, 7), (1, 6), (3, 40)]:
        A = rng.normal(size=(50, m, n)) * rng.uniform(1e-3, 1e3, size=(50, 1, n))
        U, s, _ = np.linalg.svd(A)
        got_U, got_s = linalg.left_singular(A)
        np.testing.assert_allclose(got_s, s, rtol=1e-12, atol=1e-13 * s.max())
        # same columns up to their signs: U^T got_U is diagonal with entries +-1
        overlap = np.einsum("nim,nij->nmj", U, got_U)
        np.testing.assert_allclose(abs(overlap), np.broadcast_to(np.eye(m), overlap.shape),
                                   atol=1e-10)  # fmt: skip
    # a rank-deficient row (its U spans a flat zonotope's hull) is factored as svd does
    A = rng.normal(size=(4, 3, 7))
    A[1] = np.outer([1.0, 2.0, 3.0], rng.normal(size=7))  # rank 1
    A[2] = 0.0
    U, s = linalg.left_singular(A)
    for i in (1, 2):
        want = linalg.svd(A[i : i + 1])
        np.testing.assert_array_equal(U[i], want[0][0])
        np.testing.assert_array_equal(s[i], want[1][0])
    assert linalg.left_singular(np.zeros((0, 3, 7)))[0].shape == (0, 3, 3)


def test_mass_matrix_check_keeps_its_thresholds(rng):
    check = validation.check_mass_matrix
    for _ in range(200):
        B = rng.normal(size=(4, 4))
        M = B @ B.T * 10.0 ** rng.integers(-3, 4) + 1e-2 * np.eye(4)
        M[0, 1] += rng.choice([0.5, 0.99, 1.01, 2.0]) * 1e-9 * max(1.0, np.abs(M).max())
        symmetric = np.allclose(M, M.T, rtol=0.0, atol=1e-9 * max(1.0, np.abs(M).max()))
        if symmetric:
            check(M)
        else:
            with pytest.raises(ValueError, match="M must be symmetric"):
                check(M)
    # positive definite, with the Cholesky diagonal spread just inside / outside 1e7
    for spread, ok in [(0.9e7, True), (1.1e7, False)]:
        M = np.diag([1.0, spread**-2.0])
        if ok:
            check(M)
        else:
            with pytest.raises(ValueError, match="M must be positive definite"):
                check(M)
    with pytest.raises(ValueError, match="M must be positive definite"):
        check(np.array([[1.0, 2.0], [2.0, 1.0]]))
    # a stack names its first bad state, whichever test it fails
    good = np.eye(2)
    for bad, what in [(np.array([[1.0, 2.0], [2.0, 1.0]]), "positive definite")]:
        with pytest.raises(ValueError, match=f"state 2: M must be {what}"):
            check(np.stack([good, good, bad, bad]))
    many = np.repeat(good[None], 100, axis=0)  # above the small-stack shortcut
    many[57] = [[1.0, 0.5], [0.0, 1.0]]
    with pytest.raises(ValueError, match="state 57: M must be symmetric"):
        check(many)


def test_results_show_a_one_line_summary_not_their_arrays(rng):
    # Before: reprs were 7-13 kB array dumps.
    from dynmanip import velocity_sweep

    arm = chiacchio3()
    one = analyze(arm, [1.0, 2.0, 0.5], [1.0, 1.0, 1.0], direction=[1.0, 0.0])
    many = analyze_batch(arm, rng.uniform(-2, 2, (500, 3)), rng.uniform(-2, 2, (500, 3)))
    sweep = velocity_sweep(arm, [1.0, 2.0, 0.5], [1, 1, 1], np.linspace(0, 4, 81))
    for obj in (one, one.terms, many, sweep, one.directional):
        text = repr(obj)
        assert "\n" not in text and len(text) < 300, text
    assert f"radius={one.radius:.4g}" in repr(one) and "robot='chiacchio3'" in repr(one)
    assert "states=500" in repr(many) and f"max {many.radius.max():.4g}" in repr(many)
