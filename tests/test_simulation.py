"""Forward simulation: energy conservation, the work-energy balance, saturation.

The reference for energies is the independent sympy Lagrangian in
``_reference.py`` (no pinocchio), so a wrong sign or a missing payload in the
simulator's energy bookkeeping cannot cancel out.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from _reference import PlanarChainLagrangian
from dynmanip.robot import CHIACCHIO3_LENGTHS, CHIACCHIO3_MASSES, chiacchio3
from dynmanip.simulation import Trajectory, energy_scale, simulate


@pytest.fixture(scope="module")
def arm():
    return chiacchio3(payload=6.5)


def _zero(t, q, qd):
    return np.zeros(3)


def test_zero_torque_conserves_energy(arm):
    """Released from the horizontal, the 6.5 kg arm swings chaotically for 4 s;
    total energy must stay within 1e-6 of the energy scale (the issue's requirement)."""
    traj = simulate(arm, _zero, [0.0, 0.0, 0.0], duration=4.0, kinematics=False)
    drift = np.abs(traj.total - traj.total[0]).max()
    assert np.abs(traj.qd).max() > 10.0  # it really moved
    assert drift < 1e-6 * energy_scale(arm)
    assert np.all(traj.work == 0.0)


def test_energies_match_independent_lagrangian(arm):
    ref = PlanarChainLagrangian(CHIACCHIO3_LENGTHS, CHIACCHIO3_MASSES, payload=6.5)
    traj = simulate(arm, _zero, [0.3, -0.4, 0.8], [1.0, -2.0, 0.5], duration=0.2)
    for k in (0, 57, 200):
        q, qd = traj.q[k], traj.qd[k]
        assert traj.kinetic[k] == pytest.approx(ref.kinetic_energy(q, qd), rel=1e-9, abs=1e-9)
        # Potentials may differ by a constant; compare differences to sample 0.
        dref = ref.potential_energy(q) - ref.potential_energy(traj.q[0])
        assert traj.potential[k] - traj.potential[0] == pytest.approx(dref, abs=1e-9)


def test_energy_scale_is_the_potential_range(arm):
    up = arm.potential_energy([math.pi / 2, 0, 0])
    down = arm.potential_energy([-math.pi / 2, 0, 0])
    assert energy_scale(arm) == pytest.approx(up - down)


def test_work_balances_energy_for_a_controlled_run(arm):
    """Delta E = W for a saturating PD controller: the torque switches between
    limits and the arm gains hundreds of joules, yet the balance closes."""

    def pd(t, q, qd):
        target = np.array([0.5 * math.sin(3 * t), 1.0, -1.0])
        return 300.0 * (target - q) - 20.0 * qd

    traj = simulate(arm, pd, [-math.pi / 2, 0, 0], duration=3.0)
    gained = traj.total.max() - traj.total[0]
    assert gained > 50.0
    assert traj.saturated.any()
    assert np.abs(traj.energy_error).max() < 1e-6 * energy_scale(arm)
    # The work is the time integral of tau . qd (checked by the trapezoid rule, loosely).
    power = np.sum(traj.tau * traj.qd, axis=1)
    trap = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * traj.dt)])
    assert np.abs(trap - traj.work).max() < 0.05 * np.abs(traj.work).max() + 1.0


def test_torques_saturate_at_limits(arm):
    traj = simulate(arm, lambda t, q, qd: np.array([1e3, -1e3, 50.0]), [0, 0, 0], duration=0.1)
    assert np.all(traj.tau <= arm.tau_max) and np.all(traj.tau >= arm.tau_min)
    np.testing.assert_array_equal(traj.tau[0], [100.0, -30.0, 4.0])
    assert traj.at_limit.all()
    np.testing.assert_array_equal(traj.tau_command[0], [1e3, -1e3, 50.0])


def test_attained_acceleration_is_eq3(arm):
    def pd(t, q, qd):
        return np.array([80.0, -10.0, 2.0]) * np.cos(t)

    traj = simulate(arm, pd, [0.2, 0.3, -0.4], [0.5, 0.0, -1.0], duration=0.05)
    k = 30
    q, qd, tau = traj.q[k], traj.qd[k], traj.tau[k]
    qdd = arm.forward_dynamics(q, qd, tau)
    np.testing.assert_allclose(traj.qdd[k], qdd, rtol=1e-12, atol=1e-12)
    expected = arm.jacobian(q) @ qdd + arm.jdot_qdot(q, qd)
    np.testing.assert_allclose(traj.xdd[k], expected, rtol=1e-12, atol=1e-12)
    # Eq. (1) holds for the logged accelerations.
    lhs = arm.mass_matrix(q) @ qdd + arm.coriolis(q, qd) + arm.gravity_torque(q)
    np.testing.assert_allclose(lhs, tau, atol=1e-9)


def test_rk4_converges_at_fourth_order(arm):
    """Halving dt shrinks the final-state error about 16 times."""
    q0, qd0 = [0.0, 0.5, -0.5], [0.0, 0.0, 0.0]
    ref = simulate(arm, _zero, q0, qd0, duration=0.5, dt=1.25e-4, kinematics=False).q[-1]
    errs = [
        np.abs(
            simulate(arm, _zero, q0, qd0, duration=0.5, dt=dt, kinematics=False).q[-1] - ref
        ).max()
        for dt in (4e-3, 2e-3)
    ]
    assert 10.0 < errs[0] / errs[1] < 25.0


def test_trajectory_shape(arm):
    traj = simulate(arm, _zero, [0, 0, 0], duration=0.01, dt=1e-3)
    assert isinstance(traj, Trajectory)
    assert len(traj) == 11
    assert traj.q.shape == (11, 3) and traj.xdd.shape == (11, 2) and traj.x.shape == (11, 2)
    assert traj.t[-1] == pytest.approx(0.01)
    no_kin = simulate(arm, _zero, [0, 0, 0], duration=0.01, kinematics=False)
    assert no_kin.x is None and no_kin.xdd is None


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"q0": [0, 0]}, "q0 must have 3 entries"),
        ({"q0": [0, 0, float("nan")]}, "q0 must contain only finite"),
        ({"duration": -1.0}, "duration must be a finite positive"),
        ({"dt": 0.0}, "dt must be a finite positive"),
        ({"dt": 2.0}, "dt must not exceed duration"),
        ({"policy": lambda t, q, qd: np.zeros(2)}, r"policy must return a torque of shape \(3,\)"),
        ({"policy": lambda t, q, qd: np.full(3, np.nan)}, "non-finite torque"),
    ],
)
def test_bad_input(arm, kwargs, match):
    args = {"policy": _zero, "q0": [0, 0, 0], "duration": 1.0, **kwargs}
    policy, q0 = args.pop("policy"), args.pop("q0")
    with pytest.raises(ValueError, match=match):
        simulate(arm, policy, q0, **args)


def test_negative_payload_rejected():
    with pytest.raises(ValueError, match="payload must be a finite non-negative"):
        chiacchio3(payload=-1.0)
