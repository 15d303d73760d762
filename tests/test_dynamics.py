"""Dynamics terms against an independently derived sympy Lagrangian model."""

from __future__ import annotations

import numpy as np
import pytest

from _reference import PlanarChainLagrangian
from dynmanip import Robot, chiacchio3, dynamics_terms, planar_chain, velocity_bias

CHAINS = [
    ((1.0, 0.8, 0.5), (4.0, 2.0, 0.6), 0.0),
    ((1.0, 0.8, 0.5), (4.0, 2.0, 0.6), 6.5),
    ((0.7, 0.4), (1.5, 0.9), 0.0),
    ((0.5, 0.4, 0.3, 0.2), (2.0, 1.5, 1.0, 0.5), 1.2),
]


@pytest.mark.parametrize(("lengths", "masses", "payload"), CHAINS)
def test_planar_chain_matches_lagrangian(lengths, masses, payload, rng):
    n = len(lengths)
    robot = planar_chain(lengths, masses, payload=payload, tau_limits=np.ones(n), gravity=9.81)
    ref = PlanarChainLagrangian(lengths, masses, payload=payload, gravity=9.81)
    for _ in range(10):
        q = rng.uniform(-np.pi, np.pi, n)
        qd = rng.normal(scale=2.0, size=n)
        t = dynamics_terms(robot, q, qd)
        np.testing.assert_allclose(t.M, ref.mass_matrix(q), atol=1e-12)
        np.testing.assert_allclose(t.C, ref.coriolis(q, qd), atol=1e-11)
        np.testing.assert_allclose(t.G, ref.gravity(q), atol=1e-11)
        np.testing.assert_allclose(t.J, ref.jacobian(q), atol=1e-12)
        np.testing.assert_allclose(t.jdot_qdot, ref.jdot_qdot(q, qd), atol=1e-11)
        np.testing.assert_allclose(t.x, ref.position(q), atol=1e-12)
        assert robot.kinetic_energy(q, qd) == pytest.approx(ref.kinetic_energy(q, qd), abs=1e-11)
        # Potential energies may differ by a constant datum only; both put it at y = 0.
        assert robot.potential_energy(q) == pytest.approx(ref.potential_energy(q), abs=1e-11)


def test_forward_dynamics_inverts_equation_of_motion(arm, rng):
    for _ in range(5):
        q, qd, tau = rng.normal(size=3), rng.normal(size=3), rng.uniform(-4, 4, 3)
        qdd = arm.forward_dynamics(q, qd, tau)
        np.testing.assert_allclose(
            arm.mass_matrix(q) @ qdd + arm.coriolis(q, qd) + arm.gravity_torque(q), tau, atol=1e-11
        )


def test_acceleration_identity_eq3_by_finite_differences(spatial4, rng):
    """x_dd = J q_dd + J_dot qd (Eq. 3), checked by differentiating x(q(t)) numerically."""
    q0, qd0, qdd0 = rng.normal(size=4), rng.normal(size=4), rng.normal(size=4)
    h = 1e-4

    def x_at(t):
        return spatial4.position(q0 + qd0 * t + 0.5 * qdd0 * t**2)

    fd = (x_at(h) - 2 * x_at(0.0) + x_at(-h)) / h**2
    exact = spatial4.jacobian(q0) @ qdd0 + spatial4.jdot_qdot(q0, qd0)
    np.testing.assert_allclose(fd, exact, atol=1e-5)


def test_urdf_twin_of_chiacchio3_matches_builder(data_dir, rng):
    """The same arm from a URDF (x-z plane, gravity -z) and from planar_chain (x-y, gravity -y)."""
    twin = Robot.from_urdf(data_dir / "chiacchio3_xz.urdf", "tip", axes="xz")
    arm = chiacchio3()
    np.testing.assert_array_equal(twin.tau_max, arm.tau_max)
    for _ in range(5):
        q, qd = rng.uniform(-3, 3, 3), rng.normal(size=3)
        a, b = dynamics_terms(twin, q, qd), dynamics_terms(arm, q, qd)
        for name in ("M", "C", "G", "J", "jdot_qdot", "x"):
            np.testing.assert_allclose(getattr(a, name), getattr(b, name), atol=1e-12)


@pytest.mark.parametrize("scale", [0.0, 0.5, 2.0, -3.0])
def test_velocity_bias_is_quadratic(arm, spatial4, scale, rng):
    for robot in (arm, spatial4):
        q, qd = rng.normal(size=robot.n), rng.normal(size=robot.n)
        base = dynamics_terms(robot, q, qd).x_vel
        scaled = dynamics_terms(robot, q, scale * qd).x_vel
        np.testing.assert_allclose(scaled, scale**2 * base, atol=1e-10)


def test_zero_velocity_gives_zero_velocity_bias(arm):
    t = dynamics_terms(arm, [0.3, -1.0, 2.0], [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(t.C, np.zeros(3))
    np.testing.assert_allclose(t.x_vel, 0.0, atol=1e-15)


def test_bias_functions_accept_plain_arrays():
    J = np.array([[1.0, 0.0], [0.0, 2.0]])
    M = np.diag([2.0, 4.0])
    np.testing.assert_allclose(velocity_bias(J, M, [2.0, 4.0], [1.0, 1.0]), [0.0, -1.0])


def test_gravity_is_configurable():
    q = [np.pi / 2, -np.pi / 2, -np.pi / 2]
    g1 = chiacchio3(gravity=9.81).gravity_torque(q)
    g2 = chiacchio3(gravity=1.62).gravity_torque(q)
    np.testing.assert_allclose(g2, g1 * 1.62 / 9.81)
    np.testing.assert_allclose(chiacchio3(gravity=0.0).gravity_torque(q), 0.0)


def test_one_joint_arm_has_a_matrix_jacobian():
    # Regression: pinocchio returns a (6,) vector for a one-joint arm's frame
    # Jacobian; J must still be (m, 1) in every path (single, fused, batched).
    from dynmanip.analysis import analyze, analyze_batch

    arm = planar_chain([1.0], [2.0], tau_limits=[5.0])
    q, qd = np.array([0.3]), np.array([1.5])
    ref = PlanarChainLagrangian([1.0], [2.0])
    np.testing.assert_allclose(arm.jacobian(q), ref.jacobian(q), atol=1e-12)
    t = dynamics_terms(arm, q, qd)
    assert t.J.shape == (2, 1)
    np.testing.assert_allclose(t.J, ref.jacobian(q), atol=1e-12)
    a = analyze(arm, q, qd)
    assert a.polytope.rank == 1 and a.radius == 0.0  # a segment has no interior
    b = analyze_batch(arm, q[None], qd[None])
    np.testing.assert_allclose(b.margin, [a.margin], atol=1e-9)
