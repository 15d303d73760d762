"""Tests of dynmanip.redundancy: null-space velocity, self-motion (closed form and
continuation), exit saturation and the posture search.

References are independent where they can be: the sympy Lagrangian chain of
``_reference.py`` for the dynamics and a linear program for the directional
capability; the closed-form self-motion and the numerical continuation check
each other.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import linprog

from _reference import PlanarChainLagrangian, lp_directional
from dynmanip.capability import acceleration_polytope, directional_capability
from dynmanip.redundancy import (
    exit_saturation,
    planar3_ik,
    planar3_self_motion,
    posture_search,
    project_to_position,
    refine_posture,
    self_motion,
    self_motion_velocity,
    trace_self_motion,
)
from dynmanip.robot import (
    CHIACCHIO3_LENGTHS,
    CHIACCHIO3_MASSES,
    CHIACCHIO3_TAU_LIMITS,
    Robot,
    chiacchio3,
    planar_chain,
)

DATA = Path(__file__).parent / "data"
Q0 = np.array([np.pi / 2, -np.pi / 2, -np.pi / 2])
LEFT = np.array([-1.0, 0.0])


def wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def fk(lengths, q):
    phi = np.cumsum(q, axis=-1)
    return np.stack([np.sum(lengths * np.cos(phi), -1), np.sum(lengths * np.sin(phi), -1)], axis=-1)


@pytest.fixture(scope="module")
def arm():
    return chiacchio3()


@pytest.fixture(scope="module")
def arm4():
    return Robot.from_urdf(DATA / "redundant4.urdf", "tip")


@pytest.fixture(scope="module")
def lagrangian():
    return PlanarChainLagrangian(CHIACCHIO3_LENGTHS, CHIACCHIO3_MASSES)


# ---------------------------------------------------------------------------
# self_motion_velocity
# ---------------------------------------------------------------------------


@pytest.mark.parametrize(("m", "n"), [(2, 3), (3, 4), (1, 3), (2, 5)])
def test_self_motion_velocity_keeps_end_effector_still(m, n):
    rng = np.random.default_rng(10 * m + n)
    for _ in range(20):
        J = rng.normal(size=(m, n))
        drive = int(rng.integers(n))
        speed = float(rng.uniform(-3, 3))
        qd = self_motion_velocity(J, drive, speed)
        np.testing.assert_allclose(J @ qd, 0.0, atol=1e-10 * (1 + np.abs(qd).max()))
        assert qd[drive] == pytest.approx(speed, rel=1e-12, abs=1e-12)


def test_self_motion_velocity_is_least_norm_with_more_redundancy():
    rng = np.random.default_rng(3)
    J = rng.normal(size=(2, 5))
    qd = self_motion_velocity(J, 2, 1.5)
    # Least-norm solution of [J; e_2^T] qd = [0; 1.5] by an independent route.
    A = np.vstack([J, np.eye(5)[2]])
    ref = np.linalg.lstsq(A, [0.0, 0.0, 1.5], rcond=None)[0]
    np.testing.assert_allclose(qd, ref, atol=1e-12)


def test_self_motion_velocity_chiacchio_start(arm):
    qd = self_motion_velocity(arm.jacobian(Q0), 0, 1.0)
    # J = [[-0.5, 0.5, 0.5], [0.8, 0.8, 0]]: qd2 = -qd1, qd3 = -(qd1 + qd2) ... = 2.
    np.testing.assert_allclose(qd, [1.0, -1.0, 2.0], atol=1e-12)


@pytest.mark.parametrize(
    ("J", "drive", "speed", "match"),
    [
        (np.eye(2), 0, 1.0, "no redundancy"),
        (np.ones((3, 2)), 0, 1.0, "no redundancy"),
        ([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], 3, 1.0, "drive"),
        ([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], -1, 1.0, "drive"),
        ([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], 1.0, 1.0, "drive"),
        ([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], 2, np.nan, "speed"),
        ([[1.0, 2.0, 3.0], [2.0, 4.0, 6.0]], 0, 1.0, "singular"),
        ([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]], 0, 1.0, "singular"),
        # The null space is e_3: joints 1 and 2 cannot drive it.
        ([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], 0, 1.0, "cannot drive"),
        ([[1.0, 0.0, np.inf], [0.0, 1.0, 0.0]], 0, 1.0, "finite"),
    ],
)
def test_self_motion_velocity_bad_input(J, drive, speed, match):
    with pytest.raises(ValueError, match=match):
        self_motion_velocity(J, drive, speed)


# ---------------------------------------------------------------------------
# Closed form
# ---------------------------------------------------------------------------


def test_planar3_interval_and_ends_chiacchio():
    sm = planar3_self_motion(CHIACCHIO3_LENGTHS, Q0)
    np.testing.assert_allclose(sm.x, [0.8, 0.5], atol=1e-12)
    assert sm.ends == ("folded", "straight")
    assert sm.elbow == -1 and sm.joined
    # Reach conditions, by hand: |x - p1| = |l2 - l3| at q1_min, l2 + l3 at q1_max.
    for q1, r in ((sm.q1_min, 0.3), (sm.q1_max, 1.3)):
        p1 = np.array([np.cos(q1), np.sin(q1)])
        assert np.linalg.norm(sm.x - p1) == pytest.approx(r, abs=1e-12)
    ends = sm.end_configurations()
    assert abs(wrap(ends[0, 2])) == pytest.approx(np.pi, abs=1e-6)  # folded
    assert ends[1, 2] == pytest.approx(0.0, abs=1e-6)  # straight: links 2-3 aligned
    np.testing.assert_allclose(ends[1], [2.0232, -2.3355, 0.0], atol=1e-4)


def test_planar3_branches_reach_x_and_join_at_the_ends():
    sm = planar3_self_motion(CHIACCHIO3_LENGTHS, Q0)
    q1 = np.linspace(sm.q1_min, sm.q1_max, 301)
    L = np.array(CHIACCHIO3_LENGTHS)
    for elbow in (1, -1):
        q = sm.configurations(q1, elbow)
        np.testing.assert_allclose(fk(L, q), np.tile(sm.x, (len(q1), 1)), atol=1e-7)
        assert np.all(elbow * q[1:-1, 2] > 0)
    up, down = sm.configurations(q1[[0, -1]], 1), sm.configurations(q1[[0, -1]], -1)
    np.testing.assert_allclose(wrap(up - down), 0.0, atol=1e-6)  # the branches meet
    # ... and nowhere else.
    mid = sm.configurations(q1[1:-1], 1) - sm.configurations(q1[1:-1], -1)
    assert np.all(np.abs(wrap(mid[:, 2])) > 1e-3)


def test_planar3_start_is_on_its_branch():
    sm = planar3_self_motion(CHIACCHIO3_LENGTHS, Q0)
    np.testing.assert_allclose(sm.configurations(Q0[0]), [Q0], atol=1e-12)


def test_planar3_derivative_is_the_null_space_velocity(arm):
    """d q / d q1 of the closed form equals the self-motion velocity with q1 at 1 rad/s."""
    sm = planar3_self_motion(arm.lengths, Q0)
    h = 1e-6
    for q1 in np.linspace(sm.q1_min + 0.05, sm.q1_max - 0.05, 9):
        for elbow in (1, -1):
            fd = (sm.configurations(q1 + h, elbow) - sm.configurations(q1 - h, elbow))[0] / (2 * h)
            q = sm.configurations(q1, elbow)[0]
            np.testing.assert_allclose(
                self_motion_velocity(arm.jacobian(q), 0, 1.0), fd, rtol=1e-6, atol=1e-6
            )


def test_planar3_speed_diverges_at_the_ends(arm):
    sm = planar3_self_motion(arm.lengths, Q0)
    speeds = []
    for eps in (1e-2, 1e-4, 1e-6):
        q = sm.configurations(sm.q1_max - eps)[0]
        speeds.append(np.linalg.norm(self_motion_velocity(arm.jacobian(q), 0, 1.0)))
    # |qd| ~ eps^(-1/2): a factor 10 per factor 100 in eps.
    assert speeds[1] / speeds[0] == pytest.approx(10.0, rel=0.05)
    assert speeds[2] / speeds[1] == pytest.approx(10.0, rel=0.05)
    junction = sm.end_configurations()[1]
    with pytest.raises(ValueError, match="cannot drive"):
        self_motion_velocity(arm.jacobian(junction), 0, 1.0)


@pytest.mark.parametrize(
    ("lengths", "q0", "ends"),
    [
        # Reach never tight: |x - p1| in [0.3, 0.7] within [0, 2].
        ((0.2, 1.0, 1.0), (0.3, 1.2, -2.0), ("periodic", "periodic")),
        # Only the outer reach is tight: one interval through the direction of x.
        ((1.0, 0.6, 0.6), (0.4, 2.0, 0.9), ("straight", "straight")),
        # Only the inner reach is tight (x near the base, long distal links): x = (0.5, 0).
        ((0.3, 1.5, 1.0), "ik", ("folded", "folded")),
    ],
)
def test_planar3_other_reach_cases(lengths, q0, ends):
    if q0 == "ik":
        q0 = planar3_ik(lengths, [0.5, 0.0], np.pi, elbow=1)[0]
    sm = planar3_self_motion(lengths, q0)
    assert sm.ends == ends
    assert sm.q1_min < q0[0] < sm.q1_max
    q1 = np.linspace(sm.q1_min, sm.q1_max, 101)
    for elbow in (1, -1):
        q = sm.configurations(q1, elbow)
        np.testing.assert_allclose(fk(np.array(lengths), q), np.tile(sm.x, (101, 1)), atol=1e-7)
    if ends[0] == "periodic":
        assert sm.q1_max - sm.q1_min == pytest.approx(2 * np.pi)
    else:
        with pytest.raises(ValueError, match="out of reach"):
            sm.configurations([sm.q1_max + 0.01])


def test_planar3_bad_input():
    with pytest.raises(ValueError, match="singular"):
        planar3_self_motion(CHIACCHIO3_LENGTHS, [0.0, 0.0, 0.0])  # stretched out
    with pytest.raises(ValueError, match="lengths"):
        planar3_self_motion([1.0, -0.8, 0.5], Q0)
    with pytest.raises(ValueError, match="q0"):
        planar3_self_motion(CHIACCHIO3_LENGTHS, [0.0, 0.0])
    with pytest.raises(ValueError, match="elbow"):
        planar3_ik(CHIACCHIO3_LENGTHS, [0.8, 0.5], 1.0, elbow=0)
    with pytest.raises(ValueError, match="out of reach"):
        planar3_ik(CHIACCHIO3_LENGTHS, [0.8, 0.5], 0.5, elbow=1)


# ---------------------------------------------------------------------------
# Numerical continuation
# ---------------------------------------------------------------------------


def test_continuation_matches_closed_form(arm):
    sm = planar3_self_motion(arm.lengths, Q0)
    curve = trace_self_motion(arm, Q0, step=0.02)
    assert curve.closed and curve.ends == ("closed", "closed")
    assert curve.method == "continuation"
    assert curve.position_error.max() < 1e-9
    q = curve.q
    # It covers the whole q1 interval (to within a step) ...
    assert q[:, 0].min() == pytest.approx(sm.q1_min, abs=0.02)
    assert q[:, 0].max() == pytest.approx(sm.q1_max, abs=0.02)
    # ... visits both branches, and every point lies on the closed-form branch of its sign.
    elbow = np.where(np.sin(q[:, 2]) < 0, -1, 1)
    assert set(elbow) == {-1, 1}
    for qi, e in zip(q, elbow):
        cf = sm.configurations(qi[0], int(e))[0]
        np.testing.assert_allclose(wrap(qi - cf), 0.0, atol=1e-7)
    # Consecutive points are one step apart: no jumps to a distant part of the curve.
    steps = np.linalg.norm(np.diff(q, axis=0), axis=1)
    assert steps.max() < 0.021
    # q3 winds once around while the loop closes.
    assert q[-1, 2] - q[0, 2] == pytest.approx(2 * np.pi, abs=0.05)


def test_closed_form_loop_is_closed(arm):
    loop = planar3_self_motion(arm.lengths, Q0).loop(200)
    assert loop.closed and loop.method == "closed-form"
    assert loop.position_error.max() < 1e-7
    assert set(loop.elbow) == {-1, 1}
    gaps = np.linalg.norm(wrap(np.diff(np.vstack([loop.q, loop.q[:1]]), axis=0)), axis=1)
    assert gaps.max() < 0.1  # including the gap from the last point back to the first


def test_continuation_spatial_urdf(arm4):
    q0 = np.array([0.3, 0.6, -1.0, 0.7])
    curve = trace_self_motion(arm4, q0, step=0.03)
    x0 = arm4.position(q0)
    assert len(curve) > 50
    assert curve.position_error.max() < 1e-9
    for qi in curve.q[::10]:
        np.testing.assert_allclose(arm4.position(qi), x0, atol=1e-9)
        qd = self_motion_velocity(arm4.jacobian(qi), 0, 1.0)
        np.testing.assert_allclose(arm4.jacobian(qi) @ qd, 0.0, atol=1e-9 * np.abs(qd).max())
    assert np.ptp(curve.q, axis=0).min() > 0.1  # every joint takes part in the self-motion
    assert np.linalg.norm(np.diff(curve.q, axis=0), axis=1).max() < 0.031


def test_continuation_stops_at_max_points():
    arm = planar_chain(CHIACCHIO3_LENGTHS, CHIACCHIO3_MASSES, tau_limits=CHIACCHIO3_TAU_LIMITS)
    # The planar chain has no joint limits: the loop would close; cap the points instead.
    curve = trace_self_motion(arm, Q0, step=0.02, max_points=40)
    assert not curve.closed and curve.ends == ("max_points", "max_points")
    assert len(curve) == 40


def test_continuation_stops_at_joint_limits(tmp_path):
    # redundant4 with the shoulder limited to [0.4, 0.65] rad: the loop cannot close.
    text = (DATA / "redundant4.urdf").read_text()
    old = '<limit lower="-3.1" upper="3.1" effort="45" velocity="3.0"/>'
    assert text.count(old) == 1
    path = tmp_path / "limited.urdf"
    path.write_text(text.replace(old, old.replace('-3.1" upper="3.1', '0.4" upper="0.65')))
    arm = Robot.from_urdf(path, "tip")
    curve = trace_self_motion(arm, [0.3, 0.6, -1.0, 0.7], step=0.02)
    assert not curve.closed
    assert curve.ends == ("joint_limit", "joint_limit")
    assert np.all(curve.q[:, 1] >= 0.4) and np.all(curve.q[:, 1] <= 0.65)
    assert curve.q[:, 1].max() > 0.6 and curve.q[:, 1].min() < 0.45  # it got close to both
    assert curve.position_error.max() < 1e-9


def test_continuation_bad_input(arm, arm4):
    two = planar_chain([1.0, 0.5], [1.0, 1.0], tau_limits=[10, 5])
    four = planar_chain([1.0, 0.8, 0.5, 0.3], [1, 1, 1, 1], tau_limits=[10, 10, 5, 5])
    with pytest.raises(ValueError, match="no redundancy"):
        trace_self_motion(two, [0.3, 0.4])
    with pytest.raises(ValueError, match="exactly one degree of redundancy"):
        trace_self_motion(four, [0.3, 0.4, 0.5, 0.6])
    with pytest.raises(ValueError, match="singular"):
        trace_self_motion(arm, [0.3, 0.0, 0.0])
    with pytest.raises(ValueError, match="step"):
        trace_self_motion(arm, Q0, step=0.0)
    with pytest.raises(ValueError, match="drive"):
        trace_self_motion(arm, Q0, drive=3)
    with pytest.raises(ValueError, match="q0"):
        trace_self_motion(arm4, Q0)


def test_self_motion_chooses_the_closed_form_for_a_planar_three_link_arm(arm):
    sm = planar3_self_motion(arm.lengths, Q0)
    curve = self_motion(arm, Q0, points=50)
    assert curve.method == "closed-form" and curve.closed and len(curve) == 100
    assert curve.describe() == {
        "method": "closed-form",
        "branch": "both (the whole loop)",
        "q1_range": [sm.q1_min, sm.q1_max],
        "q1_ends": list(sm.ends),
    }
    np.testing.assert_allclose(fk(arm.lengths, curve.q), np.tile(arm.position(Q0), (100, 1)))
    # the ends, where driving joint 1 needs unbounded speeds, are not sampled
    assert sm.q1_min < curve.q[:, 0].min() and curve.q[:, 0].max() < sm.q1_max
    start = self_motion(arm, Q0, points=50, branch="start")
    other = self_motion(arm, Q0, points=50, branch="other")
    assert set(start.elbow) == {sm.elbow} and set(other.elbow) == {-sm.elbow}
    np.testing.assert_array_equal(curve.q[:50], start.q)
    np.testing.assert_array_equal(curve.q[50:], other.q[::-1])
    assert not start.closed and start.branch.endswith("(the start's)")


def test_self_motion_traces_other_arms_by_continuation(arm4):
    q0 = np.array([0.3, 0.6, -1.0, 0.7])
    curve = self_motion(arm4, q0, step=0.03)
    direct = trace_self_motion(arm4, q0, step=0.03)
    np.testing.assert_array_equal(curve.q, direct.q)
    info = curve.describe()
    assert info["method"] == "continuation" and info["step"] == 0.03
    assert info["max_position_error"] < 1e-9 and info["closed"] == curve.closed


def test_self_motion_within_a_range_of_the_drive_joint(arm):
    curve = self_motion(arm, Q0, points=200)
    lo, hi = np.quantile(curve.q[:, 0], [0.2, 0.6])
    kept, one_piece = curve.within(0, lo, hi)
    assert np.all((kept[:, 0] >= lo) & (kept[:, 0] <= hi))
    assert not one_piece  # a q1 window cuts the loop on both branches: two pieces
    start = self_motion(arm, Q0, points=200, branch="start")
    kept, one_piece = start.within(0, lo, hi)
    assert one_piece and len(kept) > 50
    everything, one_piece = curve.within(0, -10.0, 10.0)
    assert one_piece and len(everything) == len(curve)
    with pytest.raises(ValueError, match="no configuration of the self-motion has joint 1"):
        curve.within(0, 5.0, 6.0)


def test_self_motion_bad_input(arm, arm4):
    four = planar_chain([1.0, 0.8, 0.5, 0.3], [1, 1, 1, 1], tau_limits=[10, 10, 5, 5])
    with pytest.raises(ValueError, match="2 degrees of redundancy"):
        self_motion(four, [0.3, 0.4, 0.5, 0.6])
    with pytest.raises(ValueError, match="branch must be one of both, start, other"):
        self_motion(arm, Q0, branch="left")
    with pytest.raises(ValueError, match="points must be a positive integer"):
        self_motion(arm, Q0, points=0)
    with pytest.raises(ValueError, match="q0 must have 4 entries"):
        self_motion(arm4, Q0)
    with pytest.raises(ValueError, match="drive"):
        self_motion(arm, Q0, drive=3)


def test_project_to_position(arm):
    q = project_to_position(arm, Q0 + [0.05, -0.02, 0.03], [0.8, 0.5])
    np.testing.assert_allclose(arm.position(q), [0.8, 0.5], atol=1e-10)
    with pytest.raises(ValueError, match="could not move"):
        project_to_position(arm, Q0, [5.0, 0.0])  # out of the workspace


# ---------------------------------------------------------------------------
# Directional capability along the self-motion vs an LP
# ---------------------------------------------------------------------------


def _reference_capability(lagrangian, q, moving):
    """Leftward capability from the sympy dynamics and an LP, independent of dynmanip."""
    M = lagrangian.mass_matrix(q)
    J = lagrangian.jacobian(q)
    G = lagrangian.gravity(q)
    if moving:
        _, _, Vt = np.linalg.svd(J)
        qd = Vt[-1] / Vt[-1][0]  # null vector with qd1 = 1
        C = lagrangian.coriolis(q, qd)
        bias = -J @ np.linalg.solve(M, C + G) + lagrangian.jdot_qdot(q, qd)
    else:
        bias = -J @ np.linalg.solve(M, G)
    A = J @ np.linalg.solve(M, np.diag(CHIACCHIO3_TAU_LIMITS))
    return lp_directional(A, bias, LEFT), A, bias


def test_capability_along_self_motion_matches_lp(arm, lagrangian):
    sm = planar3_self_motion(arm.lengths, Q0)
    q1 = np.linspace(sm.q1_min + 0.01, sm.q1_max - 0.002, 12)
    qs = sm.configurations(q1)
    search = posture_search(arm, qs, LEFT, refine=False)
    for i, q in enumerate(qs):
        for cond in ("static", "moving"):
            ref, A, bias = _reference_capability(lagrangian, q, cond == "moving")
            ours = getattr(search, f"{cond}_accel")[i]
            if ref is None:
                assert np.isnan(ours)
            else:
                assert ours == pytest.approx(ref, rel=1e-6, abs=1e-6)
    # And the self-motion velocity stored with the search is the one the LP used.
    for i, q in enumerate(qs):
        np.testing.assert_allclose(arm.jacobian(q) @ search.qd[i], 0.0, atol=1e-9)
        assert search.qd[i, 0] == pytest.approx(1.0)


def test_exit_saturation_matches_lp_solution(arm):
    """The torques saturated at the exit point are those of the LP optimum."""
    sm = planar3_self_motion(arm.lengths, Q0)
    rng = np.random.default_rng(7)
    checked = 0
    for q1 in rng.uniform(sm.q1_min + 0.02, sm.q1_max - 0.05, 15):
        q = sm.configurations(q1)[0]
        J, M, G = arm.jacobian(q), arm.mass_matrix(q), arm.gravity_torque(q)
        A = J @ np.linalg.solve(M, np.diag(arm.tau_limits))
        c = -J @ np.linalg.solve(M, G)
        P = acceleration_polytope(J, M, arm.tau_limits, x_bias=c)
        t = directional_capability(P, LEFT)
        sat = exit_saturation(P, LEFT)
        # Fix t to the optimum: the feasible tau there is unique on an edge up to the free joint.
        res = linprog(np.zeros(3), A_eq=A, b_eq=t * LEFT - c, bounds=[(-1, 1)] * 3, method="highs")
        assert res.status == 0
        tau = res.x
        for j in range(3):
            if sat[j] != 0:
                assert tau[j] == pytest.approx(sat[j], abs=1e-6)
        assert np.count_nonzero(sat) == 2  # an edge: two torques at a limit, one free
        checked += 1
    assert checked == 15


# ---------------------------------------------------------------------------
# Posture search
# ---------------------------------------------------------------------------


def test_posture_search_finds_the_papers_optima(arm):
    sm = planar3_self_motion(arm.lengths, Q0)
    search = posture_search(arm, sm.configurations(sm.grid(799)), LEFT)
    sb, mb = search.static_best, search.moving_best
    # Moving optimum near the aligned distal links (the junction [2.023, -2.336, 0]).
    assert mb.q[0] == pytest.approx(2.02, abs=0.01)
    assert abs(mb.q[2]) < 0.15
    assert mb.refined and mb.accel >= mb.grid_accel
    # More than twofold improvement.
    assert search.ratio > 2.0
    # The static optimum is elsewhere and velocity matters little there.
    assert sb.q[0] < 1.9
    assert abs(sb.accel_other - sb.accel) < 0.1 * sb.accel
    assert mb.accel_other < sb.accel  # stationary, (a) beats (c)
    d = search.to_dict()
    for key in ("static_best_q", "static_best_accel", "moving_best_q", "moving_best_accel"):
        assert key in d
    assert d["moving_at_static_best"] == pytest.approx(sb.accel_other)


def test_refine_never_worse_and_stays_on_the_curve(arm):
    sm = planar3_self_motion(arm.lengths, Q0)
    qs = sm.configurations(sm.grid(49))
    search = posture_search(arm, qs, LEFT, refine=False)
    k = int(np.nanargmax(search.static_accel))
    opt = refine_posture(arm, qs, k, LEFT, condition="static")
    assert opt.accel >= search.static_accel[k]
    np.testing.assert_allclose(arm.position(opt.q), sm.x, atol=1e-10)
    assert opt.q[0] == pytest.approx(qs[k, 0], abs=2 * (qs[1, 0] - qs[0, 0]))
    with pytest.raises(ValueError, match="condition"):
        refine_posture(arm, qs, k, LEFT, condition="fast")
    with pytest.raises(ValueError, match="index"):
        refine_posture(arm, qs, len(qs), LEFT, condition="static")


def test_posture_search_spatial(arm4):
    curve = trace_self_motion(arm4, [0.3, 0.6, -1.0, 0.7], step=0.05)
    search = posture_search(arm4, curve.q[::3], [0.0, 0.0, 1.0], refine=False)
    assert search.static_best is not None
    assert np.isfinite(search.static_accel).any()
    assert search.static_active.shape == (len(curve.q[::3]), 4)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"direction": [0.0, 0.0]}, "direction"),
        ({"direction": [1.0, 0.0, 0.0]}, "direction"),
        ({"drive": 3}, "drive"),
        ({"speed": np.inf}, "speed"),
        ({"q": np.zeros((2, 2))}, "q"),
    ],
)
def test_posture_search_bad_input(arm, kwargs, match):
    args = {"q": np.tile(Q0, (3, 1)), "direction": LEFT, **kwargs}
    q, d = args.pop("q"), args.pop("direction")
    with pytest.raises(ValueError, match=match):
        posture_search(arm, q, d, **args)
