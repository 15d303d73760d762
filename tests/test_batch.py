"""Batched analysis equals the single-state analysis, state by state.

analyze_batch runs the capability kernel of analyze on stacks of states, in
chunks, where generic and degenerate polytopes are built side by side; these
tests hold its rows to analyze at the same state (to 1e-9) on seeded states of
the planar arm and the Panda, in the inside, outside and degenerate cases, and
every row of a stacked zonotope construction to its brute-force hull.
"""

from __future__ import annotations

import importlib

import numpy as np
import pytest

import dynmanip.robot as robot_mod
from _reference import brute_force_zonotope
from dynmanip.analysis import (
    BatchAnalysis,
    analyze,
    analyze_batch,
    analyze_terms,
    iter_analyze_batch,
)
from dynmanip.robot import Robot, chiacchio3, load_robot, planar_chain

zmod = importlib.import_module("dynmanip.zonotope")

TOL = 1e-9


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


def _states(robot, N, speed, seed):
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(robot.q_min), robot.q_min, -np.pi)
    hi = np.where(np.isfinite(robot.q_max), robot.q_max, np.pi)
    Q = rng.uniform(lo, hi, (N, robot.n))
    QD = rng.normal(size=(N, robot.n))
    QD *= speed / np.linalg.norm(QD, axis=1)[:, None]
    return Q, QD


def _assert_matches_single(robot, res: BatchAnalysis, Q, QD, direction):
    for i in range(Q.shape[0]):
        a = analyze(robot, Q[i], QD[i], direction=direction)
        scale = 1.0 + np.abs(a.polytope.offsets).max()
        np.testing.assert_allclose(res.x_vel[i], a.x_vel, atol=TOL * scale, rtol=0)
        np.testing.assert_allclose(res.x_grav[i], a.x_grav, atol=TOL * scale, rtol=0)
        np.testing.assert_allclose(res.x[i], a.terms.x, atol=TOL, rtol=0)
        np.testing.assert_allclose(res.center[i], a.polytope.center, atol=TOL * scale, rtol=0)
        assert res.margin[i] == pytest.approx(a.margin, abs=TOL * scale)
        assert res.radius[i] == pytest.approx(a.radius, abs=TOL * scale)
        assert res.rank[i] == a.polytope.rank
        k = res.facet_count[i]
        assert k == a.polytope.normals.shape[0]
        np.testing.assert_allclose(res.normals[i, :k], a.polytope.normals, atol=TOL, rtol=0)
        np.testing.assert_allclose(res.offsets[i, :k], a.polytope.offsets, atol=TOL * scale)
        assert np.all(np.isnan(res.normals[i, k:])) and np.all(np.isnan(res.offsets[i, k:]))
        np.testing.assert_allclose(res.ellipsoid_radii[i], a.ellipsoid.radii, atol=TOL * scale)
        np.testing.assert_allclose(res.ellipsoid_axes[i], a.ellipsoid.axes, atol=TOL)
        if direction is not None:
            if a.directional.max is None:
                assert np.isnan(res.directional[i])
            else:
                assert res.directional[i] == pytest.approx(a.directional.max, abs=TOL * scale)


@pytest.mark.parametrize("speed", [0.0, 1.0, 6.0])
def test_planar_batch_equals_single(speed):
    arm = chiacchio3()
    Q, QD = _states(arm, 120, speed, seed=11)
    res = analyze_batch(arm, Q, QD, direction=[-1.0, 0.0], chunk_size=50)
    _assert_matches_single(arm, res, Q, QD, [-1.0, 0.0])
    if speed == 6.0:  # the case this guards: origin outside, distances from edge segments
        assert np.sum(res.margin < 0) > 10
        assert np.any(np.isnan(res.directional))


@pytest.mark.parametrize("speed", [0.0, 1.5, 9.0])
def test_panda_batch_equals_single(panda, speed):
    Q, QD = _states(panda, 60, speed, seed=5)
    res = analyze_batch(panda, Q, QD, direction=[0.0, 0.0, 1.0], chunk_size=25)
    _assert_matches_single(panda, res, Q, QD, [0.0, 0.0, 1.0])
    assert res.normals.shape == (60, 42, 3)  # n (n - 1) facets for 7 generators in 3-D
    if speed == 9.0:  # outside states: distance to facet parallelograms
        assert np.sum(res.margin < 0) >= 2


def test_panda_outside_distance_matches_lsq(panda):
    """Guards the closed-form distance to the facet parallelograms in 3-D."""
    Q, QD = _states(panda, 400, 12.0, seed=8)
    res = analyze_batch(panda, Q, QD)
    out = np.flatnonzero(res.margin < 0)[:15]
    assert out.size >= 10
    for i in out:
        assert res.margin[i] == pytest.approx(analyze(panda, Q[i], QD[i]).margin, abs=1e-9)


def test_degenerate_states_fall_back_and_pack():
    """Stretched-out planar arm: J M^-1 L has rank 1, so the polytope is flat."""
    arm = chiacchio3()
    Q = np.array([[0.3, 0.0, 0.0], [1.0, -0.5, 0.2], [0.0, 0.0, 0.0]])
    QD = np.zeros_like(Q)
    res = analyze_batch(arm, Q, QD, direction=[0.0, 1.0])
    assert res.generic.tolist() == [False, True, False]
    assert res.rank.tolist() == [1, 2, 1]
    assert res.facet_count.tolist() == [4, 6, 4]  # 2 along the segment + an equality pair
    assert np.all(res.margin[[0, 2]] <= 0)
    _assert_matches_single(arm, res, Q, QD, [0.0, 1.0])


def test_parallel_generators_merge(rng):
    """Two joints with the same effect: fewer facets than 2n, NaN padding after.

    Built from plain arrays (M = I, two equal Jacobian columns): a physical arm
    with two coincident joints would have a singular mass matrix.
    """
    from dynmanip.analysis import analyze_terms_batch
    from dynmanip.dynamics import BatchTerms, DynamicsTerms

    N, n = 6, 3
    J = rng.normal(size=(N, 2, n))
    J[:, :, 2] = 0.5 * J[:, :, 1]
    M = np.broadcast_to(np.eye(n), (N, n, n)).copy()
    C, G = rng.normal(size=(N, n)), rng.normal(size=(N, n))
    jdq, x = rng.normal(size=(N, 2)), np.zeros((N, 2))
    q = qd = np.zeros((N, n))
    limits = {"tau_min": -np.ones(n), "tau_max": np.ones(n)}
    res = analyze_terms_batch(BatchTerms(q, qd, M, C, G, J, jdq, x), **limits)
    for i in range(N):
        single = analyze_terms(DynamicsTerms(q[i], qd[i], M[i], C[i], G[i], J[i], jdq[i], x[i]),
                               **limits)  # fmt: skip
        k = res.facet_count[i]
        assert k == single.polytope.normals.shape[0] == 4 < 2 * n
        np.testing.assert_allclose(res.normals[i, :k], single.polytope.normals, atol=TOL)
        np.testing.assert_allclose(res.offsets[i, :k], single.polytope.offsets, atol=TOL)
        assert np.all(np.isnan(res.offsets[i, k:]))
        assert res.margin[i] == pytest.approx(single.margin, abs=TOL)


@pytest.mark.parametrize(
    ("bad_M", "message"),
    [
        (
            np.array([[1.0, 5.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
            "state 2: M must be symmetric",
        ),
        (-np.eye(3), "state 2: M must be positive definite"),
        (np.diag([1.0, 1.0, 1e-20]), "state 2: M must be positive definite"),
    ],
)
def test_batched_path_rejects_bad_mass_matrices_naming_the_state(bad_M, message, rng):
    from dynmanip.analysis import analyze_terms_batch
    from dynmanip.dynamics import BatchTerms

    N, n = 4, 3
    M = np.broadcast_to(np.eye(n), (N, n, n)).copy()
    M[2] = bad_M
    zeros = np.zeros((N, n))
    terms = BatchTerms(zeros, zeros, M, zeros, zeros, rng.normal(size=(N, 2, n)),
                       np.zeros((N, 2)), np.zeros((N, 2)))  # fmt: skip
    with pytest.raises(ValueError, match=message):
        analyze_terms_batch(terms, tau_min=-np.ones(n), tau_max=np.ones(n))


def test_a_bad_state_past_the_kernels_stack_is_named_by_its_row(rng):
    """A chunk larger than KERNEL_STATES runs the kernel in stacks; the error names the row."""
    from dynmanip.analysis import analyze_terms_batch
    from dynmanip.analysis._kernel import KERNEL_STATES
    from dynmanip.dynamics import BatchTerms

    N, n = KERNEL_STATES + 40, 3
    bad = KERNEL_STATES + 17
    M = np.broadcast_to(np.eye(n), (N, n, n)).copy()
    M[bad] = -np.eye(n)
    zeros = np.zeros((N, n))
    terms = BatchTerms(zeros, zeros, M, zeros, zeros, rng.normal(size=(N, 2, n)),
                       np.zeros((N, 2)), np.zeros((N, 2)))  # fmt: skip
    with pytest.raises(ValueError, match=f"state {bad}: M must be positive definite"):
        analyze_terms_batch(terms, tau_min=-np.ones(n), tau_max=np.ones(n))
    M[bad] = np.eye(n)
    whole = analyze_terms_batch(terms, tau_min=-np.ones(n), tau_max=np.ones(n))
    one = analyze_terms_batch(terms[bad : bad + 1], tau_min=-np.ones(n), tau_max=np.ones(n))
    assert len(whole) == N
    np.testing.assert_array_equal(whole.offsets[bad], one.offsets[0])


def test_singular_mass_matrix_is_rejected_by_the_single_state_path():
    arm = planar_chain([1.0, 1e-9, 1.0], [1.0, 1.0, 1.0], tau_limits=[10, 10, 10])
    with pytest.raises(ValueError, match="M must be positive definite"):
        analyze(arm, [0.3, 0.5, 0.2])


def test_chunking_does_not_change_results(panda):
    Q, QD = _states(panda, 37, 2.0, seed=1)
    whole = analyze_batch(panda, Q, QD, chunk_size=1000)
    parts = analyze_batch(panda, Q, QD, chunk_size=7)
    for name in ("x_vel", "margin", "offsets", "ellipsoid_radii"):
        np.testing.assert_array_equal(getattr(whole, name), getattr(parts, name))
    starts = [start for start, part in iter_analyze_batch(panda, Q, QD, chunk_size=10)]
    assert starts == [0, 10, 20, 30]


def test_progress_and_facets_flag():
    arm = chiacchio3()
    Q, QD = _states(arm, 25, 1.0, seed=2)
    seen = []
    res = analyze_batch(arm, Q, QD, chunk_size=10, facets=False, progress=seen.append)
    assert seen == [10, 10, 5]
    assert res.normals is None and res.offsets is None and len(res) == 25
    assert set(res.columns()) >= {"q1", "qd3", "x_vel_x", "radius", "margin", "x_vel_norm"}


def test_empty_and_default_velocity():
    arm = chiacchio3()
    assert len(analyze_batch(arm, np.zeros((0, 3)))) == 0
    res = analyze_batch(arm, [[0.2, 0.4, -0.3]])
    np.testing.assert_allclose(res.x_vel, 0.0, atol=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"Q": np.zeros((4, 2))}, "Q must have shape"),
        ({"Q": np.zeros((4, 3)), "QD": np.zeros((3, 3))}, "QD must have the shape"),
        ({"Q": np.full((2, 3), np.nan)}, "Q must contain only finite"),
        ({"Q": np.zeros((2, 3)), "chunk_size": 0}, "chunk_size"),
        ({"Q": np.zeros((2, 3)), "direction": [0.0, 0.0]}, "direction must be a non-zero"),
    ],
)
def test_bad_input_names_the_argument(kwargs, message):
    with pytest.raises(ValueError, match=message):
        analyze_batch(chiacchio3(), **kwargs)


# ------------------------------------------------------------- stacked zonotopes
def _random_generators(rng, m, k, case):
    G = rng.normal(size=(m, k)) * rng.uniform(0.1, 100.0)
    if case == "parallel":
        G[:, 1] = -2.0 * G[:, 0]
    if case == "coplanar" and m == 3:
        G[:, 2] = G[:, 0] - 0.3 * G[:, 1]
    if case == "zero":
        G[:, -1] = 0.0
    if case.startswith("short"):  # one generator eps times the others: vertices 2 |h| apart
        G[:, int(rng.integers(k))] *= float(case.split("-", 1)[1])
    return G


CASES = ["generic", "parallel", "coplanar", "zero", "short-1e-2", "short-1e-5", "short-3e-8"]


@pytest.mark.parametrize("m", [2, 3])
@pytest.mark.parametrize("case", CASES)
def test_a_stack_of_zonotopes_is_its_brute_force_hulls(m, case):
    """zonotope_batch builds the generic rows of a stack together and the others (zero,
    parallel, coplanar generators) one by one; mixed in one stack, every row must be the
    hull of its 2^k corners, and the same as the zonotope built alone."""
    rng = np.random.default_rng(1000 * m + CASES.index(case))  # fixed: str hashes are salted
    k = 5
    G = np.stack([_random_generators(rng, m, k, case if i % 2 else "generic") for i in range(24)])
    C = rng.normal(size=(24, m)) * 10.0
    batch = zmod.zonotope_batch(G, C, vertices=True)
    for i in range(24):
        scale = np.abs(G[i]).max() + np.abs(C[i]).max()
        verts, normals, offsets = brute_force_zonotope(G[i], C[i])
        f = int(batch.facet_count[i])
        assert f == normals.shape[0], f"row {i}: {f} facets, the hull has {normals.shape[0]}"
        slack = batch.offsets[i, :f][None, :] - verts @ batch.normals[i, :f].T
        assert slack.min() > -1e-9 * scale  # every corner of the hull inside every facet
        np.testing.assert_allclose(slack.min(axis=0), 0.0, atol=1e-9 * scale)  # all tight
        ours = batch.vertices[i]
        assert ours.shape == verts.shape
        gap = np.linalg.norm(ours[:, None, :] - verts[None, :, :], axis=2)
        assert gap.min(axis=1).max() < 1e-9 * scale  # the same vertex set
        alone = zmod.zonotope(G[i], C[i])
        np.testing.assert_allclose(alone.offsets, batch.offsets[i, :f], rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(alone.normals, batch.normals[i, :f], rtol=0, atol=1e-12)
    generic = batch.generic
    assert generic[::2].all()  # random generators are in generic position
    if case in ("parallel", "zero") or (case == "coplanar" and m == 3):
        assert not generic[1::2].any()


def test_asymmetric_limits_and_task_axes(panda):
    """Centre offset J M^-1 (tau_min + tau_max) / 2, and task spaces of 1 and 2 axes."""
    arm = planar_chain(
        [1.0, 0.7, 0.4], [3.0, 2.0, 1.0], tau_min=[-80, -10, -3], tau_max=[40, 30, 5]
    )
    Q, QD = _states(arm, 40, 3.0, seed=21)
    _assert_matches_single(arm, analyze_batch(arm, Q, QD, direction=[0, 1]), Q, QD, [0, 1])
    path = robot_mod.example_robot_data_dir() + "/ur_description/urdf/ur5_robot.urdf"
    for axes, direction in (("xz", [1.0, -1.0]), ("z", [1.0])):
        ur = Robot.from_urdf(
            path,
            "tool0",
            axes=axes,
            tau_min=[-150, -150, -150, -28, -28, -28],
            tau_max=[100, 150, 120, 28, 20, 28],
        )
        Q, QD = _states(ur, 30, 2.0, seed=22)
        res = analyze_batch(ur, Q, QD, direction=direction)
        assert res.normals.shape[2] == len(axes)
        _assert_matches_single(ur, res, Q, QD, direction)


def test_fewer_joints_than_task_dimensions():
    """n = 2 joints in 3-D: every polytope is flat (rank 2), every state falls back."""
    path = robot_mod.example_robot_data_dir() + "/ur_description/urdf/ur5_robot.urdf"
    locked = ["elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]
    ur = Robot.from_urdf(path, "tool0", locked_joints=locked)
    Q, QD = _states(ur, 8, 1.0, seed=23)
    res = analyze_batch(ur, Q, QD, direction=[0.0, 0.0, 1.0])
    assert ur.n == 2 and np.all(res.rank <= 2) and not res.generic.any()
    assert np.all(res.margin <= 0) and np.all(res.ellipsoid_radii[:, 2] == 0)
    _assert_matches_single(ur, res, Q, QD, [0.0, 0.0, 1.0])
