"""Dynamics terms at a state and the acceleration biases of Eqs. (6) and (7).

This module is the only place the biases are computed.  The bias functions
take plain arrays -- one state ``J (m, n), M (n, n)`` or a stack
``J (N, m, n), M (N, n, n)`` alike -- so they work for any source of ``M``,
``C``, ``G``, ``J`` and ``jdot_qdot``; :func:`dynamics_terms` and
:meth:`RobotModel.batch_terms <dynmanip.robot.RobotModel.batch_terms>` fill
them in from a robot.

Two layers:

* :func:`velocity_bias`, :func:`gravity_bias` and :func:`torque_to_acceleration`
  validate their arguments (shapes, finiteness, a symmetric positive definite M);
* :func:`acceleration_map`, :func:`velocity_bias_from_map` and
  :func:`gravity_bias_from_map` are the formulas themselves on validated
  arrays, for kernels that validate once and then evaluate many terms.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _linalg
from ._records import build, summary_repr
from ._validation import StateError, as_real_array, check_mass_matrix, check_vector

__all__ = [
    "BatchTerms",
    "DynamicsTerms",
    "dynamics_terms",
    "velocity_bias",
    "gravity_bias",
    "torque_to_acceleration",
    "single_torque_to_acceleration",
    "acceleration_map",
    "velocity_bias_from_map",
    "gravity_bias_from_map",
    "check_terms",
    "check_term_shapes",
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
        Task Jacobian (world-aligned axes).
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

    def __repr__(self) -> str:
        n, m = self.M.shape[-1], self.J.shape[-2]
        return summary_repr(self, q=self.q, qd=self.qd, n=n, m=m, x=self.x)

    def stack(self) -> BatchTerms:
        """These terms as a stack of one state."""
        return BatchTerms(*(getattr(self, f.name)[None] for f in fields(self)))


@dataclass
class BatchTerms:
    """The terms of Eqs. (1)-(3) at N states, stacked along the first axis (treat as read-only).

    The arrays are those of :class:`DynamicsTerms` with a leading state axis;
    ``terms[i]`` is the :class:`DynamicsTerms` of state ``i`` and
    ``terms[a:b]`` a smaller stack.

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

    def __repr__(self) -> str:
        N, m, n = self.J.shape
        return summary_repr(self, states=N, n=n, m=m)

    def __getitem__(self, index):
        """State ``index`` (an int) as :class:`DynamicsTerms`; a slice or an index array of
        states as :class:`BatchTerms`."""
        one = isinstance(index, int | np.integer)
        return build(
            DynamicsTerms if one else BatchTerms,
            q=self.q[index],
            qd=self.qd[index],
            M=self.M[index],
            C=self.C[index],
            G=self.G[index],
            J=self.J[index],
            jdot_qdot=self.jdot_qdot[index],
            x=self.x[index],
        )

    def replace(self, **changes) -> BatchTerms:
        """A copy with some fields replaced (e.g. ``C`` and ``jdot_qdot`` zero: at rest)."""
        return dataclasses.replace(self, **changes)

    @property
    def x_vel(self) -> NDArray[np.float64]:
        """Velocity biases, Eq. (6), shape (N, m)."""
        return velocity_bias(self.J, self.M, self.C, self.jdot_qdot)

    @property
    def x_grav(self) -> NDArray[np.float64]:
        """Gravity biases, Eq. (7), shape (N, m)."""
        return gravity_bias(self.J, self.M, self.G)


def check_term_shapes(terms: BatchTerms) -> None:
    """Raise a ValueError unless the stacked terms have consistent shapes (and m >= 1)."""
    shape = terms.J.shape
    if len(shape) != 3:
        raise ValueError(f"J must have shape (N, m, n), got {shape}")
    N, m, n = shape
    vec, task = (N, n), (N, m)
    want = (vec, vec, (N, n, n), vec, vec, task, task)
    got = (terms.q.shape, terms.qd.shape, terms.M.shape, terms.C.shape, terms.G.shape,
           terms.jdot_qdot.shape, terms.x.shape)  # fmt: skip
    if got != want:
        names = ("q", "qd", "M", "C", "G", "jdot_qdot", "x")
        name, w, g = next((nm, w, g) for nm, w, g in zip(names, want, got) if w != g)
        raise ValueError(f"{name} must have shape {w} to match J {shape}, got {g}")
    if m == 0:
        raise ValueError("J must have at least one row (a task dimension m >= 1)")


def check_terms(terms: BatchTerms) -> None:
    """Raise a ValueError for terms of inconsistent shapes or that are not finite.

    The message names the first bad state and says which input is too large:
    the joint velocity (``C`` and ``J_dot qd`` grow with ``|qd|^2``) or gravity
    (``G``).
    """
    check_term_shapes(terms)
    for name in ("M", "J", "G", "C", "jdot_qdot"):
        arr = getattr(terms, name)
        finite = np.isfinite(arr.reshape(arr.shape[0], -1)).all(axis=1)
        if finite.all():
            continue
        i = int(np.flatnonzero(~finite)[0])
        if name in ("C", "jdot_qdot"):
            reason = (
                "qd is too large: the velocity terms C and J_dot qd overflow at "
                f"qd = {terms.qd[i].tolist()}"
            )
        elif name == "G":
            reason = "gravity is too large: the gravity torque G overflows"
        else:
            reason = f"{name} is not finite at q = {terms.q[i].tolist()}"
        raise StateError(reason, state=i, states=len(terms))


def dynamics_terms(robot, q: ArrayLike, qd: ArrayLike) -> DynamicsTerms:
    """Evaluate M, C, G, J, J_dot qd and x for ``robot`` at (q, qd).

    Parameters
    ----------
    robot : RobotModel
    q, qd : (n,) array_like
        Joint positions and velocities.

    Returns
    -------
    DynamicsTerms

    Raises
    ------
    ValueError
        For a wrong shape or non-finite input, or terms that overflow.

    Examples
    --------
    >>> from dynmanip.robot import chiacchio3
    >>> t = dynamics_terms(chiacchio3(), [1.5708, -1.5708, -1.5708], [1, 1, 1])
    >>> t.jdot_qdot.round(3).tolist()
    [-3.2, 3.5]
    """
    q = check_vector("q", q, robot.n)
    qd = check_vector("qd", qd, robot.n)
    terms = robot.batch_terms(q[None], qd[None], check_input=False)
    check_terms(terms)
    return terms[0]


# --------------------------------------------------------------------------- formulas
def _apply(A: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
    """``A @ v`` for one ``(m, n) @ (n,)`` or a stack ``(N, m, n) @ (N, n)``."""
    return (A @ v[..., None])[..., 0]


def acceleration_map(J: NDArray[np.float64], M: NDArray[np.float64]) -> NDArray[np.float64]:
    """``J M^-1``, the map from joint torque to end-effector acceleration, on validated arrays.

    ``J (..., m, n)`` and a symmetric positive definite ``M (..., n, n)``:
    ``(M^-1 J^T)^T = J M^-1``.  Shape ``(..., m, n)``.
    """
    return _linalg.solve(M, J.swapaxes(-1, -2)).swapaxes(-1, -2)


def velocity_bias_from_map(
    JMinv: NDArray[np.float64], C: NDArray[np.float64], jdot_qdot: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Eq. (6) from ``J M^-1``: ``x_vel = -J M^-1 C + J_dot qd``, shape ``(..., m)``."""
    return jdot_qdot - _apply(JMinv, C)


def gravity_bias_from_map(
    JMinv: NDArray[np.float64], G: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Eq. (7) from ``J M^-1``: ``x_grav = -J M^-1 G``, shape ``(..., m)``."""
    return -_apply(JMinv, G)


# --------------------------------------------------------------------------- checked API
def _as_stack(name: str, value: ArrayLike, ndim: int) -> NDArray[np.float64]:
    arr = as_real_array(name, value)
    if arr.ndim not in (ndim, ndim + 1):
        raise ValueError(
            f"{name} must have {ndim} dimensions (or {ndim + 1} for a stack of states), "
            f"got an array of shape {arr.shape}"
        )
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} must contain only finite numbers")
    return arr


def _checked_map(J: ArrayLike, M: ArrayLike) -> NDArray[np.float64]:
    M = _as_stack("M", M, 2)
    J = _as_stack("J", J, 2)
    n = M.shape[-1]
    if M.shape[-2] != n:
        raise ValueError(f"M must be square, got shape {M.shape}")
    if J.shape[-1] != n or J.ndim != M.ndim or J.shape[:-2] != M.shape[:-2]:
        want = (*M.shape[:-2], "m", n)
        raise ValueError(f"J must have shape {want} to match M {M.shape}, got {J.shape}")
    if J.shape[-2] == 0:
        raise ValueError("J must have at least one row (a task dimension m >= 1)")
    check_mass_matrix(M)
    return acceleration_map(J, M)


def _checked_torque(name: str, value: ArrayLike, JMinv: NDArray[np.float64]):
    arr = _as_stack(name, value, 1)
    if arr.shape != JMinv.shape[:-2] + JMinv.shape[-1:]:
        raise ValueError(
            f"{name} must have shape {JMinv.shape[:-2] + JMinv.shape[-1:]}, got {arr.shape}"
        )
    return arr


def torque_to_acceleration(J: ArrayLike, M: ArrayLike) -> NDArray[np.float64]:
    """The map J M^-1 from joint torque to end-effector acceleration.

    Parameters
    ----------
    J : (m, n) or (N, m, n) array_like
    M : (n, n) or (N, n, n) array_like
        Symmetric positive definite mass matrix (or stack).

    Returns
    -------
    (m, n) or (N, m, n) ndarray

    Raises
    ------
    ValueError
        If the shapes do not match or M is not symmetric positive definite
        (e.g. a URDF link without mass or inertia makes it singular).
    """
    return _checked_map(J, M)


def single_torque_to_acceleration(J: ArrayLike, M: ArrayLike, what: str) -> NDArray[np.float64]:
    """:func:`torque_to_acceleration` for one state, ``(m, n)``: a stack is refused by name.

    ``what`` names the one object being built (``"polytope"``, ``"ellipsoid"``).
    """
    JMinv = _checked_map(J, M)
    if JMinv.ndim != 2:
        raise ValueError(f"J must have shape (m, n) for one {what}, got {np.shape(J)}")
    return JMinv


def velocity_bias(
    J: ArrayLike, M: ArrayLike, C: ArrayLike, jdot_qdot: ArrayLike
) -> NDArray[np.float64]:
    """End-effector acceleration due to joint velocity, Eq. (6).

    .. math:: \\ddot{x}_{vel} = -J M^{-1} C + \\dot{J}\\dot{q}

    Parameters
    ----------
    J : (m, n) array_like
        Or a stack (N, m, n); the other arguments then have the same leading axis.
    M : (n, n) array_like
    C : (n,) array_like
    jdot_qdot : (m,) array_like

    Returns
    -------
    x_vel : (m,) or (N, m) ndarray

    Examples
    --------
    >>> velocity_bias([[1.0, 0.0]], [[2.0, 0.0], [0.0, 1.0]], [4.0, 1.0], [0.5]).tolist()
    [-1.5]
    """
    JMinv = _checked_map(J, M)
    C = _checked_torque("C", C, JMinv)
    jdot_qdot = _as_stack("jdot_qdot", jdot_qdot, 1)
    if jdot_qdot.shape != JMinv.shape[:-1]:
        raise ValueError(f"jdot_qdot must have shape {JMinv.shape[:-1]}, got {jdot_qdot.shape}")
    return velocity_bias_from_map(JMinv, C, jdot_qdot)


def gravity_bias(J: ArrayLike, M: ArrayLike, G: ArrayLike) -> NDArray[np.float64]:
    """End-effector acceleration due to gravity, Eq. (7).

    .. math:: \\ddot{x}_{grav} = -J M^{-1} G

    Parameters
    ----------
    J : (m, n) array_like
        Or a stack (N, m, n); the other arguments then have the same leading axis.
    M : (n, n) array_like
    G : (n,) array_like

    Returns
    -------
    x_grav : (m,) or (N, m) ndarray
    """
    JMinv = _checked_map(J, M)
    return gravity_bias_from_map(JMinv, _checked_torque("G", G, JMinv))
