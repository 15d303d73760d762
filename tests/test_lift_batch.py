"""Batched lift rollouts: the closed-form planar dynamics against pinocchio, the cost kernel.

The reference is :func:`dynmanip.simulation.simulate` (pinocchio's ABA, one arm at
a time) and the independent sympy Lagrangian of ``_reference``; the batch must
give the same trajectories, energies, cost and success.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from _reference import PlanarChainLagrangian
from dynmanip.lift import LiftTask, PolicyEncoding, initial_policy, lift_cost, lift_success, rollout
from dynmanip.lift._batch import batch_rollout, chain_coefficients
from dynmanip.lift._task import cost_batch, success_batch
from dynmanip.robot import CHIACCHIO3_LENGTHS, CHIACCHIO3_MASSES, chiacchio3, planar_chain


@pytest.fixture(scope="module")
def task():
    return LiftTask(chiacchio3(payload=6.5), duration=1.5, hold=0.5)


def _policies(task, count, seed):
    enc = PolicyEncoding.for_task(task)
    z0 = enc.encode(initial_policy(task))
    rng = np.random.default_rng(seed)
    Z = z0 + 0.4 * rng.standard_normal((count, z0.size))
    Z[:, -1] = rng.uniform(0.1, 1.0, count)  # switch inside the episode
    return enc, Z


def test_batch_matches_pinocchio_rollouts(task):
    enc, Z = _policies(task, 5, seed=0)
    run = batch_rollout(task.robot, enc.theta(Z), task.q_start, duration=task.duration, dt=task.dt)
    assert run.q.shape == (5, 1501, 3) and run.finite.all()
    for i, z in enumerate(Z):
        ref = rollout(enc.decode(z), task, kinematics=False)
        np.testing.assert_allclose(run.q[i], ref.q, atol=1e-8)
        np.testing.assert_allclose(run.qd[i], ref.qd, atol=1e-7)
        np.testing.assert_allclose(run.potential[i], ref.potential, atol=1e-7)
        assert cost_batch(run.t, run.q[i : i + 1], run.qd[i : i + 1], run.potential[i : i + 1],
                          task)[0] == pytest.approx(lift_cost(ref, task), abs=1e-7)  # fmt: skip
        ok, e, v = success_batch(run.t, run.q[i : i + 1], run.qd[i : i + 1], task)
        rep = lift_success(ref, task)
        assert bool(ok[0]) == rep.success
        assert e[0] == pytest.approx(rep.max_angle_error, abs=1e-7)


def test_batch_follows_the_motor_lines_and_friction_like_simulate():
    """With an actuator model (issue 11) the batched search sees the same arm as
    ``simulate``: the torque box at each step's speed, friction at every RK4 stage."""
    arm = chiacchio3(payload=6.5).with_actuators(no_load_speed=3.0, viscous=0.4, coulomb=0.3)
    task = LiftTask(arm, duration=1.0, hold=0.3)
    enc, Z = _policies(task, 3, seed=4)
    run = batch_rollout(arm, enc.theta(Z), task.q_start, duration=task.duration, dt=task.dt)
    ideal = batch_rollout(
        task.robot.with_actuators(no_load_speed=np.inf, viscous=0.0, coulomb=0.0),
        enc.theta(Z), task.q_start, duration=task.duration, dt=task.dt,
    )  # fmt: skip
    assert np.abs(run.q - ideal.q).max() > 1e-3  # the actuators change the motion
    for i, z in enumerate(Z):
        ref = rollout(enc.decode(z), task, kinematics=False)
        np.testing.assert_allclose(run.q[i], ref.q, atol=1e-8)
        np.testing.assert_allclose(run.qd[i], ref.qd, atol=1e-7)


def test_batch_does_not_depend_on_how_the_population_is_split(task):
    enc, Z = _policies(task, 7, seed=1)
    whole = batch_rollout(task.robot, enc.theta(Z), task.q_start, duration=0.5, dt=task.dt)
    parts = [batch_rollout(task.robot, enc.theta(Z[i : i + 3]), task.q_start, duration=0.5,
                           dt=task.dt) for i in range(0, 7, 3)]  # fmt: skip
    assert np.array_equal(np.concatenate([p.q for p in parts]), whole.q)


@pytest.mark.parametrize("payload", [0.0, 2.5])
def test_chain_dynamics_match_the_sympy_lagrangian(payload):
    """M(q) and G(q) rebuilt from the coefficients equal the independent reference."""
    arm = chiacchio3(payload=payload)
    a, b = chain_coefficients(arm)
    ref = PlanarChainLagrangian(CHIACCHIO3_LENGTHS, CHIACCHIO3_MASSES, payload=payload)
    rng = np.random.default_rng(2)
    T = np.tril(np.ones((3, 3)))  # phi = T q
    for q in rng.uniform(-math.pi, math.pi, (4, 3)):
        phi = T @ q
        M_abs = a * np.cos(phi[:, None] - phi[None, :])
        np.testing.assert_allclose(T.T @ M_abs @ T, ref.mass_matrix(q), atol=1e-10)
        np.testing.assert_allclose(T.T @ (arm.gravity * b * np.cos(phi)), ref.gravity(q),
                                   atol=1e-10)  # fmt: skip


def test_a_diverging_rollout_is_flagged_and_costs_inf():
    arm = planar_chain([1.0, 1.0], [1.0, 1e-9], tau_limits=[1e9, 1e9])
    task = LiftTask(arm, duration=0.2, hold=0.1)
    theta = np.array([[0, 0, 1e9, 1e9, 1e9, 1e9, 0, 0, 1e9, 1e9, 1e9, 1e9, 0.0]])
    run = batch_rollout(arm, theta, task.q_start, duration=0.2, dt=0.01)
    assert not run.finite[0]
    assert cost_batch(run.t, run.q, run.qd, run.potential, task)[0] == math.inf
