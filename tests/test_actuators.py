"""Real actuators (issue 11): motor torque-speed lines, friction and joint-speed limits.

The polytope with the per-state box and the friction bias is checked against an
independent brute-force hull of all 2^n torque corners; ideal actuators (and
omega0 -> inf) against today's results; the refusals and flags by their messages.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from dynmanip import analyze, analyze_batch, chiacchio3, load_robot, planar_chain
from dynmanip._validation import StateError
from dynmanip.actuators import actuator_model
from dynmanip.simulation import simulate
from dynmanip.velocity_map import robustness_along, velocity_analysis

CASE_A_Q = np.array([np.pi / 2, -np.pi / 2, -np.pi / 2])


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")  # needs example-robot-data, as the other Panda tests


def _box(qd, w0, lo, hi):
    """The motor box written out joint by joint (the test's own reading of the issue)."""
    out_lo, out_hi = np.array(lo, dtype=float), np.array(hi, dtype=float)
    for j in range(len(qd)):
        if np.isfinite(w0[j]):
            out_hi[j] = hi[j] * min(1.0, 1.0 - qd[j] / w0[j])
            out_lo[j] = lo[j] * min(1.0, 1.0 + qd[j] / w0[j])
    return out_lo, out_hi


def _corners(robot, q, qd, w0, B, F):
    """All 2^n corners of the per-state box through J M^-1, plus the bias with friction."""
    t = robot.batch_terms(q[None], qd[None])[0]
    lo, hi = _box(qd, w0, robot.tau_min, robot.tau_max)
    tau_f = B * qd + F * np.sign(qd)
    JMinv = t.J @ np.linalg.inv(t.M)
    bias = JMinv @ (-t.C - t.G - tau_f) + t.jdot_qdot
    taus = np.array([np.where(c, hi, lo) for c in itertools.product([0, 1], repeat=robot.n)])
    return taus @ JMinv.T + bias, JMinv @ -tau_f, lo, hi


def _random_actuators(rng, n):
    return rng.uniform(2.0, 8.0, n), rng.uniform(0.0, 0.3, n), rng.uniform(0.0, 0.3, n)


@pytest.mark.parametrize("which", ["chiacchio3", "panda"])
def test_polytope_equals_the_brute_force_hull_of_the_modified_box(which, rng, request):
    robot = chiacchio3() if which == "chiacchio3" else request.getfixturevalue("panda")
    for _ in range(6):
        w0, B, F = _random_actuators(rng, robot.n)
        arm = robot.with_actuators(no_load_speed=w0, viscous=B, coulomb=F, qd_limits=np.inf)
        lo = np.where(np.isfinite(robot.q_min), robot.q_min, -np.pi)
        hi = np.where(np.isfinite(robot.q_max), robot.q_max, np.pi)
        q = rng.uniform(lo, hi)
        qd = rng.uniform(-1.6, 1.6, robot.n) * w0  # past omega0 on some joints, below 2 omega0
        a = analyze(arm, q, qd)
        pts, x_fric, box_lo, box_hi = _corners(arm, q, qd, w0, B, F)
        np.testing.assert_allclose(a.tau_min, box_lo, rtol=1e-13, atol=1e-12)
        np.testing.assert_allclose(a.tau_max, box_hi, rtol=1e-13, atol=1e-12)
        np.testing.assert_allclose(a.x_fric, x_fric, rtol=1e-9, atol=1e-9)
        scale = float(np.abs(pts).max())
        hull = ConvexHull(pts)
        # the same support in every facet direction of either polytope
        for u in np.vstack([a.polytope.normals, hull.equations[:, :-1]]):
            assert (a.polytope.vertices @ u).max() == pytest.approx(
                (pts @ u).max(), abs=1e-9 * scale
            )
        np.testing.assert_allclose(a.polytope.offsets, (a.polytope.normals @ pts.T).max(axis=1),
                                   atol=1e-9 * scale)  # fmt: skip
        r_hull = max(0.0, float((-hull.equations[:, -1]).min()))
        assert a.radius == pytest.approx(r_hull, abs=1e-9 * scale)
        batch = analyze_batch(arm, q[None], qd[None])
        assert batch.radius[0] == pytest.approx(a.radius, rel=1e-12, abs=1e-12 * scale)
        np.testing.assert_allclose(batch.x_fric[0], a.x_fric, rtol=1e-12, atol=1e-12)
        np.testing.assert_array_equal(batch.tau_max[0], a.tau_max)


def test_asymmetric_limits_follow_each_directions_peak():
    arm = planar_chain([1.0, 0.5], [2.0, 1.0], tau_min=[-50, -10], tau_max=[100, 10])
    act = actuator_model(2, no_load_speed=[4.0, 2.0])
    lo, hi = act.limits([[2.0, -1.0]], arm.tau_min, arm.tau_max)
    np.testing.assert_allclose(hi, [[50.0, 10.0]])  # 100 (1 - 2/4); backwards: full
    np.testing.assert_allclose(lo, [[-50.0, -5.0]])  # forwards: full; -10 (1 - 1/2)
    np.testing.assert_allclose(act.empty_speed(arm.tau_min, arm.tau_max), [6.0, 4.0])
    with pytest.raises(StateError, match=r"joint 1 moves at qd = 6 rad/s.*from \|qd\| = 6"):
        act.limits([[6.0, 0.0]], arm.tau_min, arm.tau_max)
    act.limits([[-7.9, 0.0]], arm.tau_min, arm.tau_max)  # backwards it empties at 12


def test_a_motor_line_needs_limits_around_zero():
    with pytest.raises(ValueError, match="joint 2 has a torque-speed line.*tau_min <= 0"):
        planar_chain([1.0, 1.0], [1.0, 1.0], tau_min=[-1, 1], tau_max=[1, 2], no_load_speed=3)


@pytest.mark.parametrize("which", ["chiacchio3", "panda"])
def test_omega0_to_infinity_and_no_friction_is_todays_analysis(which, request):
    robot = chiacchio3() if which == "chiacchio3" else request.getfixturevalue("panda")
    far = robot.with_actuators(no_load_speed=1e15)  # through the motor-line code path
    ideal = robot.with_actuators(no_load_speed=np.inf, viscous=0.0, coulomb=0.0)
    rng = np.random.default_rng(11)
    lo = np.where(np.isfinite(robot.q_min), robot.q_min, -np.pi)
    hi = np.where(np.isfinite(robot.q_max), robot.q_max, np.pi)
    Q = rng.uniform(lo, hi, size=(40, robot.n))
    QD = rng.normal(size=(40, robot.n)) * 2.0
    d = np.ones(robot.m) / np.sqrt(robot.m)
    today = analyze_batch(robot, Q, QD, direction=d)
    for other in (far, ideal):
        res = analyze_batch(other, Q, QD, direction=d)
        for name in ("x_vel", "x_grav", "x_bias", "center", "radius", "margin", "directional",
                     "ellipsoid_radii", "offsets"):  # fmt: skip
            a, b = getattr(res, name), getattr(today, name)
            scale = max(1.0, float(np.nanmax(np.abs(b))))
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * scale, err_msg=name)
        assert not res.x_fric.any()
    for i in range(3):
        a, b = analyze(far, Q[i], QD[i]).to_dict(), analyze(robot, Q[i], QD[i]).to_dict()
        np.testing.assert_allclose(a["polytope"]["vertices"], b["polytope"]["vertices"],
                                   rtol=1e-12, atol=1e-10)  # fmt: skip
        assert a["radius"] == pytest.approx(b["radius"], rel=1e-12, abs=1e-12)
        np.testing.assert_allclose(a["tau_max"], b["tau_max"], rtol=1e-12)
    va, vb = velocity_analysis(far, Q[0]), velocity_analysis(robot, Q[0])
    assert va.robustness_actuators.safe_speed == pytest.approx(vb.robustness.safe_speed, rel=1e-9)
    assert vb.robustness_actuators is vb.robustness  # ideal: one and the same


def test_ideal_actuators_keep_existing_json_values_bit_for_bit(arm):
    plain = analyze(arm, CASE_A_Q, [1, 1, 1]).to_dict()
    ideal = analyze(arm.with_actuators(viscous=0, coulomb=0), CASE_A_Q, [1, 1, 1]).to_dict()
    assert plain == ideal
    assert plain["x_fric"] == [0.0, 0.0] and plain["tau_max"] == [100.0, 30.0, 4.0]


def test_beyond_twice_omega0_is_refused_naming_joint_and_speed(arm):
    motors = arm.with_actuators(no_load_speed=4.0)
    with pytest.raises(StateError, match=r"^joint 1 moves at qd = 8 rad/s.*no torque left"):
        analyze(motors, CASE_A_Q, [8.0, 0.0, 0.0])
    with pytest.raises(StateError, match=r"^state 2: joint 3 moves at qd = -9 rad/s"):
        analyze_batch(motors, np.tile(CASE_A_Q, (3, 1)), [[0, 0, 0], [1, 1, 1], [0, 0, -9]])
    a = analyze(motors, CASE_A_Q, [7.9, 0.0, 0.0])  # just below: a thin box, a polytope
    assert a.tau_max[0] == pytest.approx(100 * (1 - 7.9 / 4)) and a.tau_min[0] == -100


def test_a_joint_beyond_its_speed_limit_is_flagged(panda):
    assert panda.actuators.qd_limits.tolist() == [2.175] * 4 + [2.61] * 3  # the URDF's
    q = np.zeros(7)
    qd = np.zeros(7)
    qd[4] = -3.0
    a = analyze(panda, q, qd)
    assert not a.qd_within_limits and a.over_speed_joints == (4,)
    assert a.to_dict()["over_speed_joints"] == [4] and "over_speed_joints" in repr(a)
    assert analyze(panda, q, qd / 2).qd_within_limits
    b = analyze_batch(panda, np.zeros((2, 7)), np.vstack([qd, qd / 2]))
    assert b.qd_within_limits.tolist() == [False, True]
    assert b.columns()["qd_within_limits"].tolist() == [0, 1]
    # the flag does not change the analysis
    free = panda.with_actuators(qd_limits=np.inf)
    assert analyze(free, q, qd).qd_within_limits
    assert analyze(free, q, qd).radius == a.radius


def test_urdf_velocity_zero_means_unknown(data_dir):
    from dynmanip import Robot

    robot = Robot.from_urdf(data_dir / "spatial4.urdf", "tool")
    raw = np.array(robot.pinocchio_model.velocityLimit)
    expect = np.where((raw > 0) & (raw < 1e10), raw, np.inf)
    np.testing.assert_array_equal(robot.actuators.qd_limits, expect)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"no_load_speed": -1.0}, "no_load_speed must be positive"),
        ({"no_load_speed": [4.0, 0.0, 4.0]}, "no_load_speed must be positive"),
        ({"viscous": np.nan}, "viscous must contain only finite numbers"),
        ({"coulomb": np.inf}, "coulomb must contain only finite numbers"),
        ({"coulomb": -0.1}, "coulomb must be non-negative"),
        ({"qd_limits": [1.0, 2.0]}, "qd_limits must have 1 or 3 entries"),
        ({"viscous": "0.1"}, "viscous must be numeric"),
    ],
)
def test_bad_actuator_values_are_named(arm, kwargs, match):
    with pytest.raises(ValueError, match=match):
        arm.with_actuators(**kwargs)


def test_the_actuators_survive_rebuilds_and_pickling(arm):
    import pickle

    motors = arm.with_actuators(no_load_speed=[4, 5, 6], coulomb=0.1)
    for other in (pickle.loads(pickle.dumps(motors)), motors.with_payload(2.0),
                  motors.with_limits(tau_limits=[50, 20, 3])):  # fmt: skip
        assert other.actuators == motors.actuators
    kept = motors.with_actuators(viscous=0.2)
    assert kept.actuators.no_load_speed.tolist() == [4, 5, 6]
    assert kept.actuators.coulomb.tolist() == [0.1] * 3
    assert load_robot("chiacchio3", no_load_speed=4).actuators.no_load_speed.tolist() == [4.0] * 3


def test_safe_speed_with_motors_is_lower_and_the_bound_holds(arm, rng):
    motors = arm.with_actuators(no_load_speed=4.0, viscous=0.1, coulomb=0.2)
    va = velocity_analysis(motors, CASE_A_Q)
    ideal, real = va.robustness, va.robustness_actuators
    assert real.safe_speed < ideal.safe_speed and real.zero_speed < ideal.zero_speed
    assert ideal.safe_speed == pytest.approx(velocity_analysis(arm, CASE_A_Q).robustness.safe_speed)
    assert real.empty_speed == 8.0
    d = va.to_dict(1.0)
    assert d["safe_speed_actuators"] == real.safe_speed and d["safe_speed"] == ideal.safe_speed
    # a certified bound: no state with |qd| <= v has a smaller r* (seeded random states)
    for v in (0.5, 1.0, 2.0):
        U = rng.normal(size=(3000, 3))
        U *= v * rng.uniform(0, 1, (3000, 1)) ** (1 / 3) / np.linalg.norm(U, axis=1, keepdims=True)
        actual = analyze_batch(motors, np.tile(CASE_A_Q, (3000, 1)), U, facets=False).radius
        assert actual.min() >= real.radius(v) - 1e-9
        assert actual.min() <= 1.5 * real.radius(v) + 1e-9  # and not far off
    along = robustness_along(motors, np.tile(CASE_A_Q, (50, 1)), U[:50])
    assert along.violations() == 0
    # at the safe speed the bound is fraction x stationary, just as without motors
    assert real.radius(real.safe_speed) == pytest.approx(0.5 * real.stationary_radius, rel=1e-9)


def test_panda_bound_holds_with_motors(panda, rng):
    motors = panda.with_actuators(no_load_speed=3.0, viscous=0.5, coulomb=0.5)
    q = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
    real = velocity_analysis(motors, q).robustness_actuators
    U = rng.normal(size=(1500, 7))
    U *= 1.0 / np.linalg.norm(U, axis=1, keepdims=True)
    actual = analyze_batch(motors, np.tile(q, (1500, 1)), U, facets=False).radius
    assert actual.min() >= real.radius(1.0) - 1e-9


def test_simulation_saturates_at_the_motor_line_and_balances_friction_work():
    arm = chiacchio3(payload=1.0).with_actuators(no_load_speed=3.0, viscous=0.3, coulomb=0.2)
    traj = simulate(arm, lambda t, q, qd: np.array([100.0, -30.0, 4.0]), [0, 0, 0], duration=0.6)
    box_lo, box_hi = traj.tau_min_at, traj.tau_max_at
    assert np.all(traj.tau <= box_hi) and np.all(traj.tau >= box_lo)
    fast = np.abs(traj.qd[:, 0]) > 0.5
    assert fast.any() and np.all(traj.tau[fast, 0] < 100.0)  # the line cut the torque
    assert np.all(traj.friction_work[1:] < 0)
    scale = float(np.abs(traj.work).max())
    assert np.abs(traj.energy_error).max() < 1e-3 * scale
    ideal = simulate(chiacchio3(payload=1.0), lambda t, q, qd: np.zeros(3), [0, 0, 0], duration=0.2)
    assert ideal.tau_min_at is None and ideal.friction_work is None
