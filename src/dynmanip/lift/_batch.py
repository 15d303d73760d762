"""Rollouts of many switching-PD policies at once, on the closed-form dynamics of a planar chain.

The policy search spends nearly all its time simulating.  :func:`rollout`
(:func:`dynamics.simulation.simulate`) steps one arm with pinocchio's ABA,
four calls per RK4 step; :func:`batch_rollout` steps a whole population of
arms with the same fixed-step RK4 and zero-order-hold torque, each step one
set of array operations over the population, so its cost per rollout falls
with the population size.

The dynamics are those of a chain of uniform rods with a point payload at the
tip (:func:`~dynmanip.robot.planar_chain`), written in absolute link angles
``phi = cumsum(q)``:

.. math:: \\sum_k a_{jk} \\cos(\\phi_j - \\phi_k) \\ddot\\phi_k
          + \\sum_k a_{jk} \\sin(\\phi_j - \\phi_k) \\dot\\phi_k^2
          + g\\, b_j \\cos\\phi_j = \\tau_j - \\tau_{j+1}

with ``a_jk = sum_bodies m r_j r_k (+ m_j l_j^2 / 12 on the diagonal)`` and
``b_j = sum_bodies m r_j``, ``r_j`` the lever of a body along link ``j``
(``l_j`` for bodies beyond link ``j``, ``l_j / 2`` for rod ``j`` itself).  It
is Eq. (1) for this robot, checked against pinocchio's ABA in the tests (the
same trajectory to about 1e-9 rad).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..robot import PlanarChain, actuators_of, torque_limits

__all__ = ["BatchRollout", "batch_rollout", "chain_coefficients"]


def chain_coefficients(robot: PlanarChain) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The inertia coefficients ``a`` (n, n) in kg m^2 and gravity levers ``b`` (n,) in kg m.

    See the module docstring; ``U = g sum_j b_j sin(phi_j)`` is the potential energy.
    """
    lengths, masses, n = robot.lengths, robot.masses, robot.n
    bodies = [(masses[i], i, 0.5) for i in range(n)] + [(robot.payload, n - 1, 1.0)]
    a = np.zeros((n, n))
    b = np.zeros(n)
    for m, link, frac in bodies:
        r = np.where(np.arange(n) < link, lengths, 0.0)
        r[link] = frac * lengths[link]
        a += m * np.outer(r, r)
        b += m * r
    a += np.diag(masses * lengths**2 / 12.0)
    return a, b


@dataclass(frozen=True)
class BatchRollout:
    """A population of simulated lifts, sampled at every step.

    Attributes
    ----------
    t : (k,) ndarray
        Sample times in s.
    q, qd : (p, k, n) ndarray
        Joint positions (rad) and velocities (rad/s) of each of the ``p`` rollouts.
    potential : (p, k) ndarray
        Gravitational potential energy in J.
    finite : (p,) ndarray of bool
        False for a rollout that diverged (its later samples are not finite).
    """

    t: NDArray[np.float64]
    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    potential: NDArray[np.float64]
    finite: NDArray[np.bool_]


def batch_rollout(
    robot: PlanarChain,
    theta: NDArray[np.float64],
    q0: NDArray[np.float64],
    *,
    duration: float,
    dt: float,
) -> BatchRollout:
    """Simulate ``p`` switching-PD policies (raw position errors) from ``q0`` at rest.

    Parameters
    ----------
    robot : PlanarChain
    theta : (p, 6 n + 1) ndarray
        Policies as :meth:`~dynmanip.lift.SwitchingPDPolicy.to_vector` rows.
    q0 : (n,) ndarray
        Initial joint positions in rad.
    duration, dt : float
        Episode length and fixed step in s.

    Returns
    -------
    BatchRollout
    """
    n = robot.n
    theta = np.atleast_2d(np.asarray(theta, dtype=float))
    p = theta.shape[0]
    if theta.shape[1] != 6 * n + 1:
        raise ValueError(f"theta must have shape (p, {6 * n + 1}), got {theta.shape}")
    blocks = [theta[:, i * n : (i + 1) * n] for i in range(6)]
    t_switch = theta[:, -1]
    lo, hi = torque_limits(robot)
    act = actuators_of(robot)  # motor lines and friction as in simulate()
    lined, rubbing = act.has_motor_lines, act.has_friction
    a, b = chain_coefficients(robot)
    gb = robot.gravity * b
    steps = int(round(duration / dt))
    k = steps + 1
    t = np.arange(k) * dt

    phi = np.broadcast_to(np.cumsum(q0), (p, n)).copy()
    w = np.zeros((p, n))
    phi_log = np.empty((k, p, n))
    w_log = np.empty((k, p, n))

    def on_links(tau):  # joint torques -> torques on the absolute angles
        rhs = tau.copy()
        rhs[:, :-1] -= tau[:, 1:]
        return rhs

    def relative(phi):  # absolute link angles (or rates) -> joint angles (or rates)
        q = phi.copy()
        q[:, 1:] -= phi[:, :-1]
        return q

    def accel(phi, w, rhs_tau, tau):
        if rubbing:  # friction at every stage's velocity, as simulate() does
            rhs_tau = on_links(tau - act.friction(relative(w)))
        d = phi[:, :, None] - phi[:, None, :]
        M = a * np.cos(d)
        S = a * np.sin(d)  # a_jk sin(phi_j - phi_k)
        rhs = rhs_tau - np.einsum("pjk,pk->pj", S, w * w) - gb * np.cos(phi)
        return np.linalg.solve(M, rhs[:, :, None])[:, :, 0]

    half, sixth = 0.5 * dt, dt / 6.0
    phase1 = np.ones(p, dtype=bool)
    ref, kp, kd = blocks[0], blocks[1], blocks[2]
    with np.errstate(all="ignore"):  # a diverging rollout is flagged by ``finite``
        for i in range(k):
            phi_log[i], w_log[i] = phi, w
            if i == steps:
                break
            now1 = t[i] < t_switch
            if not np.array_equal(now1, phase1):
                phase1 = now1
                sel = phase1[:, None]
                ref = np.where(sel, blocks[0], blocks[3])
                kp = np.where(sel, blocks[1], blocks[4])
                kd = np.where(sel, blocks[2], blocks[5])
            q, qd = relative(phi), relative(w)
            box_lo, box_hi = act.limits(qd, lo, hi, empty="brake") if lined else (lo, hi)
            tau = np.minimum(np.maximum(kp * (ref - q) - kd * qd, box_lo), box_hi)
            rhs_tau = None if rubbing else on_links(tau)
            k1 = accel(phi, w, rhs_tau, tau)
            w2 = w + half * k1
            k2 = accel(phi + half * w, w2, rhs_tau, tau)
            w3 = w + half * k2
            k3 = accel(phi + half * w2, w3, rhs_tau, tau)
            w4 = w + dt * k3
            k4 = accel(phi + dt * w3, w4, rhs_tau, tau)
            phi = phi + sixth * (w + 2.0 * w2 + 2.0 * w3 + w4)
            w = w + sixth * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        phi_log = phi_log.transpose(1, 0, 2)
        w_log = w_log.transpose(1, 0, 2)
        potential = np.sin(phi_log) @ gb
    q_log = np.diff(phi_log, axis=2, prepend=0.0)
    qd_log = np.diff(w_log, axis=2, prepend=0.0)
    finite = np.isfinite(w_log).all(axis=(1, 2)) & np.isfinite(phi_log).all(axis=(1, 2))
    return BatchRollout(t=t, q=q_log, qd=qd_log, potential=potential, finite=finite)
