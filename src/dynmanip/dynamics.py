"""Dynamics terms at a state and the acceleration biases of Eqs. (6), (7) and (12).

The bias functions take plain arrays, so they work for any source of ``M``,
``C``, ``G``, ``J`` and ``jdot_qdot``; :func:`dynamics_terms` fills them in
from a :class:`~dynmanip.robot.Robot`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _linalg
from ._validation import check_matrix, check_square, check_vector

__all__ = [
    "BatchTerms",
    "DynamicsTerms",
    "dynamics_terms",
    "velocity_bias",
    "gravity_bias",
    "torque_to_acceleration",
]


@dataclass(frozen=True)
class DynamicsTerms:
    """The terms of Eqs. (1)-(3) at one state (q, qd).

    Attributes
    ----------
    q, qd : (n,) ndarray
        Joint positions (rad or m) and velocities.
    M : (n, n) ndarray
        Mass matrix.
    C : (n,) ndarray
        Coriolis and centrifugal torques.
    G : (n,) ndarray
        Gravity torques.
    J : (m, n) ndarray
        Translational task Jacobian.
    jdot_qdot : (m,) ndarray
        J_dot qd, the end-effector acceleration at zero joint acceleration.
    x : (m,) ndarray
        End-effector position.
    """

    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    M: NDArray[np.float64]
    C: NDArray[np.float64]
    G: NDArray[np.float64]
    J: NDArray[np.float64]
    jdot_qdot: NDArray[np.float64]
    x: NDArray[np.float64]

    @property
    def x_vel(self) -> NDArray[np.float64]:
        """Velocity bias, Eq. (6), shape (m,)."""
        return velocity_bias(self.J, self.M, self.C, self.jdot_qdot)

    @property
    def x_grav(self) -> NDArray[np.float64]:
        """Gravity bias, Eq. (7), shape (m,)."""
        return gravity_bias(self.J, self.M, self.G)

    @property
    def x_bias(self) -> NDArray[np.float64]:
        """Total bias x_vel + x_grav, Eq. (12), shape (m,)."""
        return self.x_vel + self.x_grav


@dataclass(frozen=True)
class BatchTerms:
    """The terms of Eqs. (1)-(3) at N states, stacked along the first axis.

    Filled by :meth:`dynmanip.robot.Robot.batch_terms`; the arrays are those
    of :class:`DynamicsTerms` with a leading state axis.

    Attributes
    ----------
    q, qd : (N, n) ndarray
    M : (N, n, n) ndarray
    C, G : (N, n) ndarray
    J : (N, m, n) ndarray
    jdot_qdot, x : (N, m) ndarray
    """

    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    M: NDArray[np.float64]
    C: NDArray[np.float64]
    G: NDArray[np.float64]
    J: NDArray[np.float64]
    jdot_qdot: NDArray[np.float64]
    x: NDArray[np.float64]

    def __len__(self) -> int:
        return int(self.q.shape[0])


def dynamics_terms(robot, q: ArrayLike, qd: ArrayLike) -> DynamicsTerms:
    """Evaluate M, C, G, J, J_dot qd and x for ``robot`` at (q, qd).

    Parameters
    ----------
    robot : Robot
    q, qd : (n,) array_like
        Joint positions and velocities.

    Returns
    -------
    DynamicsTerms

    Examples
    --------
    >>> from dynmanip.robot import chiacchio3
    >>> t = dynamics_terms(chiacchio3(), [1.5708, -1.5708, -1.5708], [1, 1, 1])
    >>> t.jdot_qdot.round(3).tolist()
    [-3.2, 3.5]
    """
    q = check_vector("q", q, robot.n)
    qd = check_vector("qd", qd, robot.n)
    if hasattr(robot, "_state_terms"):  # a Robot: one fused pass over pinocchio
        terms = DynamicsTerms(q, qd, *robot._state_terms(q, qd))
    else:
        terms = DynamicsTerms(
            q=q,
            qd=qd,
            M=robot.mass_matrix(q),
            C=robot.coriolis(q, qd),
            G=robot.gravity_torque(q),
            J=robot.jacobian(q),
            jdot_qdot=robot.jdot_qdot(q, qd),
            x=robot.position(q),
        )
    if not (np.isfinite(terms.C).all() and np.isfinite(terms.jdot_qdot).all()):
        raise ValueError(f"qd is too large: the velocity terms overflow at qd = {qd.tolist()}")
    return terms


def torque_to_acceleration(J: ArrayLike, M: ArrayLike) -> NDArray[np.float64]:
    """The map J M^-1 from joint torque to end-effector acceleration, shape (m, n).

    Parameters
    ----------
    J : (m, n) array_like
    M : (n, n) array_like
        Symmetric positive definite mass matrix.

    Returns
    -------
    (m, n) ndarray

    Raises
    ------
    ValueError
        If M is not symmetric positive definite (e.g. a URDF link without
        mass or inertia makes it singular).
    """
    M = check_square("M", M)
    J = check_matrix("J", J, (None, M.shape[0]))
    _check_symmetric(M)
    _check_positive_definite(M)
    return _jminv(J, M)


def _check_symmetric(M: NDArray[np.float64]) -> None:
    """Raise unless the finite square ``M`` is symmetric to 1e-9 of its largest entry.

    ``max |M - M^T| <= atol`` is ``np.allclose(M, M.T, rtol=0, atol=atol)`` for
    finite M, at a tenth of the cost.
    """
    scale = max(1.0, float(np.abs(M).max(initial=0.0)))
    if float(np.abs(M - M.T).max(initial=0.0)) > 1e-9 * scale:
        raise ValueError("M must be symmetric (a mass matrix), got an asymmetric matrix")


def _check_positive_definite(M: NDArray[np.float64]) -> None:
    """Raise unless the symmetric ``M`` is positive definite and not singular to ~1e14."""
    diag = _linalg.cholesky_diagonal(M)  # the cheapest test of positive definiteness
    # Cholesky succeeds on matrices that are singular to working precision; the
    # spread of its diagonal bounds the conditioning from below, so reject ~1e14.
    if not diag or not min(diag) > 1e-7 * max(diag):
        raise ValueError(
            "M must be positive definite; a singular mass matrix usually means a moving link "
            "without mass or inertia"
        )


def _jminv(J: NDArray[np.float64], M: NDArray[np.float64]) -> NDArray[np.float64]:
    """J M^-1 for a validated J and a checked (symmetric positive definite) M."""
    return _linalg.solve(M, J.T).T  # M is symmetric: (M^-1 J^T)^T = J M^-1


def velocity_bias(
    J: ArrayLike, M: ArrayLike, C: ArrayLike, jdot_qdot: ArrayLike
) -> NDArray[np.float64]:
    """End-effector acceleration due to joint velocity, Eq. (6).

    .. math:: \\ddot{x}_{vel} = -J M^{-1} C + \\dot{J}\\dot{q}

    Parameters
    ----------
    J : (m, n) array_like
    M : (n, n) array_like
    C : (n,) array_like
    jdot_qdot : (m,) array_like

    Returns
    -------
    x_vel : (m,) ndarray
    """
    JMinv = torque_to_acceleration(J, M)
    C = check_vector("C", C, JMinv.shape[1])
    jdot_qdot = check_vector("jdot_qdot", jdot_qdot, JMinv.shape[0])
    return -JMinv @ C + jdot_qdot


def gravity_bias(J: ArrayLike, M: ArrayLike, G: ArrayLike) -> NDArray[np.float64]:
    """End-effector acceleration due to gravity, Eq. (7).

    .. math:: \\ddot{x}_{grav} = -J M^{-1} G

    Parameters
    ----------
    J : (m, n) array_like
    M : (n, n) array_like
    G : (n,) array_like

    Returns
    -------
    x_grav : (m,) ndarray
    """
    JMinv = torque_to_acceleration(J, M)
    G = check_vector("G", G, JMinv.shape[1])
    return -JMinv @ G
