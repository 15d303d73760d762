"""Robot models: the one adapter around pinocchio.

This is the only module that imports :mod:`pinocchio`.  Everything else in
dynmanip works on the plain arrays this module returns (``M``, ``C``, ``G``,
``J``, ``jdot_qdot``), so the geometry can be tested and reused without a
robot model.

Three ways to get a :class:`Robot`:

* :func:`chiacchio3` -- the paper's planar three-link arm (Section III);
* :func:`planar_chain` -- any planar chain of uniform rods, optionally with a
  point payload at the tip (case study C uses 6.5 kg);
* :func:`Robot.from_urdf` -- any fixed-base URDF arm, with the task space the
  3-D position of a named frame (or a subset of its axes).

Conventions
-----------
Joint angles of planar chains are *relative*: link ``i`` points along the
absolute angle ``q[0] + ... + q[i]`` measured from the +x axis, the arm moves
in the x-y plane and gravity acts along -y.  The task vector is the position
of the end-effector frame in the world frame; its Jacobian is the translational
part of the frame Jacobian expressed in world-aligned axes, and ``jdot_qdot``
is the *classical* (not spatial) acceleration of that point at zero joint
acceleration, so that Eq. (3) of the paper holds: x_dd = J q_dd + jdot_qdot.
"""

from __future__ import annotations

import contextlib
import functools
import os
import sys
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import check_matrix, check_torque_limits, check_vector
from .dynamics import BatchTerms

__all__ = [
    "Robot",
    "RobotModelError",
    "chiacchio3",
    "planar_chain",
    "load_robot",
    "robot_names",
    "example_robot_data_dir",
    "CHIACCHIO3_LENGTHS",
    "CHIACCHIO3_MASSES",
    "CHIACCHIO3_TAU_LIMITS",
    "STANDARD_GRAVITY",
]

STANDARD_GRAVITY = 9.81
"""Default gravitational acceleration in m/s^2."""

CHIACCHIO3_LENGTHS = (1.0, 0.8, 0.5)
CHIACCHIO3_MASSES = (4.0, 2.0, 0.6)
CHIACCHIO3_TAU_LIMITS = (100.0, 30.0, 4.0)

_AXIS_INDEX = {"x": 0, "y": 1, "z": 2}


class RobotModelError(ValueError):
    """A robot description that cannot be used (unreadable URDF, unknown frame, ...)."""


@contextlib.contextmanager
def _captured_native_stderr():
    """Capture what C++ code writes to file descriptor 2 (urdfdom prints parse errors there).

    Yields a list that receives the captured text, so callers can fold it
    into one error message instead of letting it spill onto the terminal.
    """
    captured: list[str] = []
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield captured
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            captured.append(tmp.read().decode(errors="replace"))


def _pin():
    # Imported lazily: importing dynmanip must not pay for pinocchio.
    import pinocchio

    return pinocchio


def _parse_axes(axes: str | Sequence[int]) -> tuple[int, ...]:
    if isinstance(axes, str):
        if not axes or any(c not in _AXIS_INDEX for c in axes.lower()):
            raise ValueError(f"axes must be letters from 'xyz', got {axes!r}")
        idx = tuple(_AXIS_INDEX[c] for c in axes.lower())
    else:
        idx = tuple(int(a) for a in axes)
        if not idx or any(a not in (0, 1, 2) for a in idx):
            raise ValueError(f"axes must be indices in 0..2, got {list(axes)!r}")
    if len(set(idx)) != len(idx):
        raise ValueError(f"axes must not repeat, got {axes!r}")
    return idx


@dataclass(frozen=True)
class _Description:
    """How a robot was built, kept so it can be rebuilt (e.g. in another process)."""

    kind: str
    params: tuple


class Robot:
    """A serial arm with a task frame and actuator torque limits.

    Do not construct directly; use :func:`chiacchio3`, :func:`planar_chain` or
    :meth:`Robot.from_urdf`.

    Attributes
    ----------
    name : str
        Human-readable name (``"chiacchio3"``, the URDF's robot name, ...).
    n : int
        Number of joints (degrees of freedom).
    m : int
        Task-space dimension (2 for planar arms, 3 for a URDF frame position).
    tau_min, tau_max : (n,) ndarray
        Actuator torque limits in N m (N for prismatic joints).
    frame : str
        Name of the end-effector frame.
    axes : tuple of int
        World axes that make up the task vector.
    gravity : float
        Magnitude of gravitational acceleration in m/s^2.
    joint_names : list of str
    q_min, q_max : (n,) ndarray
        Joint position limits (``-inf``/``inf`` where the model gives none).
    """

    def __init__(
        self,
        model,
        frame: str,
        *,
        name: str,
        axes: Sequence[int],
        tau_min: NDArray[np.float64],
        tau_max: NDArray[np.float64],
        planar: bool,
        description: _Description,
    ) -> None:
        pin = _pin()
        if not model.existFrame(frame):
            known = ", ".join(f.name for f in model.frames if f.name != "universe")
            raise RobotModelError(f"unknown frame {frame!r}; the model has: {known}")
        if model.nq != model.nv:
            raise RobotModelError(
                "only joints with one position coordinate per velocity (revolute, prismatic) "
                f"are supported; this model has nq={model.nq}, nv={model.nv}"
            )
        self._model = model
        self._data = model.createData()
        self._frame_id = model.getFrameId(frame)
        self._pin = pin
        self.name = name
        self.frame = frame
        self.axes = tuple(axes)
        self.n = int(model.nv)
        self.m = len(self.axes)
        self.tau_min = np.array(tau_min, dtype=float)
        self.tau_max = np.array(tau_max, dtype=float)
        self.gravity = float(np.linalg.norm(model.gravity.linear))
        self.planar = planar
        self.joint_names = [str(nm) for nm in list(model.names)[1:]]
        lower = np.array(model.lowerPositionLimit, dtype=float)
        upper = np.array(model.upperPositionLimit, dtype=float)
        # pinocchio marks "no limit" with huge finite numbers; report them as infinite.
        lower[lower < -1e10] = -np.inf
        upper[upper > 1e10] = np.inf
        self.q_min, self.q_max = lower, upper
        self._description = description
        # a slice when the task axes are the leading ones (no fancy-index copy per call)
        m = len(self.axes)
        self._axes_list = slice(0, m) if self.axes == tuple(range(m)) else list(self.axes)
        self._zeros = np.zeros(self.n)
        self._lower = np.tril_indices(self.n, -1)  # crba fills the upper triangle only
        self._lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

    # ------------------------------------------------------------------ builders
    @classmethod
    def from_urdf(
        cls,
        path: str | os.PathLike,
        frame: str,
        *,
        axes: str | Sequence[int] = "xyz",
        tau_limits: ArrayLike | None = None,
        tau_min: ArrayLike | None = None,
        tau_max: ArrayLike | None = None,
        gravity: float = STANDARD_GRAVITY,
        locked_joints: Sequence[str] = (),
        name: str | None = None,
    ) -> Robot:
        """Load a fixed-base arm from a URDF file.

        Parameters
        ----------
        path : path-like
            URDF file.
        frame : str
            Name of the end-effector frame (a link or joint name in the URDF).
        axes : str or sequence of int, default "xyz"
            World axes of the frame position that form the task vector.
        tau_limits : (n,) array_like, optional
            Symmetric torque limits; by default the URDF ``effort`` limits.
        tau_min, tau_max : (n,) array_like, optional
            Asymmetric torque limits, keyword-only pair.
        gravity : float, default 9.81
            Gravitational acceleration along world -z, in m/s^2.
        locked_joints : sequence of str
            Joints removed from the chain and held at their neutral position
            (e.g. the fingers of a gripper).
        name : str, optional
            Overrides the URDF robot name.

        Raises
        ------
        RobotModelError
            If the file cannot be read or parsed, the frame does not exist, a
            joint has no usable effort limit, or the model has joints with
            more position than velocity coordinates.
        """
        pin = _pin()
        path = os.fspath(path)
        if not isinstance(frame, str) or not frame:
            raise RobotModelError(f"frame must be the name of a URDF link or joint, got {frame!r}")
        if not os.path.isfile(path):
            raise RobotModelError(f"URDF file not found: {path}")
        try:
            with _captured_native_stderr() as native:
                model = pin.buildModelFromUrdf(path)
        except Exception as exc:  # pinocchio raises bare RuntimeError/ValueError on bad XML
            detail = " ".join(" ".join(native).split())
            reason = " ".join(str(exc).split())
            extra = f" (parser: {detail})" if detail else ""
            raise RobotModelError(f"cannot parse URDF {path}: {reason}{extra}") from exc
        if locked_joints:
            missing = [j for j in locked_joints if not model.existJointName(j)]
            if missing:
                raise RobotModelError(f"unknown joints to lock: {missing}")
            ids = [model.getJointId(j) for j in locked_joints]
            model = pin.buildReducedModel(model, ids, pin.neutral(model))
        if model.nv == 0:
            raise RobotModelError(f"URDF {path} has no movable joints")
        _set_gravity(model, gravity, axis=2)
        if tau_limits is None and tau_min is None and tau_max is None:
            effort = np.array(model.effortLimit, dtype=float)
            bad = [
                nm for nm, e in zip(list(model.names)[1:], effort) if not (np.isfinite(e) and e > 0)
            ]
            if bad:
                raise RobotModelError(
                    f"URDF gives no positive effort limit for joints {bad}; pass tau_limits"
                )
            tau_limits = effort
        lo, hi = check_torque_limits(model.nv, tau_limits, tau_min=tau_min, tau_max=tau_max)
        axes_idx = _parse_axes(axes)
        desc = _Description(
            "urdf",
            (path, frame, axes_idx, tuple(lo), tuple(hi), gravity, tuple(locked_joints), name),
        )
        return cls(
            model,
            frame,
            name=name or model.name,
            axes=axes_idx,
            tau_min=lo,
            tau_max=hi,
            planar=False,
            description=desc,
        )

    # ------------------------------------------------------------- dynamics
    def _check_q(self, q: ArrayLike) -> NDArray[np.float64]:
        return check_vector("q", q, self.n)

    def _check_qd(self, qd: ArrayLike) -> NDArray[np.float64]:
        return check_vector("qd", qd, self.n)

    def _select(self, vec3: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(vec3)[list(self.axes)]

    def mass_matrix(self, q: ArrayLike) -> NDArray[np.float64]:
        """Joint-space mass matrix M(q), shape (n, n), Eq. (1)."""
        q = self._check_q(q)
        M = self._pin.crba(self._model, self._data, q)
        return np.triu(M) + np.triu(M, 1).T

    def gravity_torque(self, q: ArrayLike) -> NDArray[np.float64]:
        """Gravity torque vector G(q), shape (n,), Eq. (1)."""
        q = self._check_q(q)
        return np.array(self._pin.computeGeneralizedGravity(self._model, self._data, q))

    def coriolis(self, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]:
        """Coriolis and centrifugal torque vector C(q, qd), shape (n,), Eq. (1)."""
        q, qd = self._check_q(q), self._check_qd(qd)
        nle = self._pin.nonLinearEffects(self._model, self._data, q, qd)
        return np.array(nle) - self.gravity_torque(q)

    def position(self, q: ArrayLike) -> NDArray[np.float64]:
        """Task vector x(q): the end-effector position along :attr:`axes`, shape (m,)."""
        q = self._check_q(q)
        pin = self._pin
        pin.forwardKinematics(self._model, self._data, q)
        pin.updateFramePlacements(self._model, self._data)
        return self._select(self._data.oMf[self._frame_id].translation).copy()

    def jacobian(self, q: ArrayLike) -> NDArray[np.float64]:
        """Translational task Jacobian J(q), shape (m, n), Eq. (2)."""
        q = self._check_q(q)
        pin = self._pin
        J6 = pin.computeFrameJacobian(
            self._model, self._data, q, self._frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        # pinocchio returns a (6,) vector, not a (6, 1) matrix, for a one-joint arm
        return np.array(J6).reshape(6, self.n)[:3][list(self.axes)]

    def jdot_qdot(self, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]:
        """Classical acceleration of the end-effector at zero joint acceleration, shape (m,).

        This is the J_dot(q, qd) qd term of Eq. (3).
        """
        q, qd = self._check_q(q), self._check_qd(qd)
        pin = self._pin
        pin.forwardKinematics(self._model, self._data, q, qd, np.zeros(self.n))
        acc = pin.getFrameClassicalAcceleration(
            self._model, self._data, self._frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        return self._select(acc.linear).copy()

    def forward_dynamics(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike) -> NDArray[np.float64]:
        """Joint accelerations q_dd = M^-1 (tau - C - G), shape (n,)."""
        q, qd = self._check_q(q), self._check_qd(qd)
        tau = check_vector("tau", tau, self.n)
        return np.array(self._pin.aba(self._model, self._data, q, qd, tau))

    def forward_dynamics_unchecked(
        self, q: NDArray[np.float64], qd: NDArray[np.float64], tau: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """:meth:`forward_dynamics` without input checks, for integrator inner loops.

        The caller guarantees finite float64 arrays of shape (n,); skipping the
        checks makes a call about eight times cheaper, which dominates the cost
        of a simulated rollout.  Returns a new (n,) array.
        """
        return np.array(self._pin.aba(self._model, self._data, q, qd, tau))

    def energies_unchecked(
        self, q: NDArray[np.float64], qd: NDArray[np.float64]
    ) -> tuple[float, float]:
        """Kinetic and potential energy in J without input checks, for integrator loops."""
        pin = self._pin
        return (
            float(pin.computeKineticEnergy(self._model, self._data, q, qd)),
            float(pin.computePotentialEnergy(self._model, self._data, q)),
        )

    def kinetic_energy(self, q: ArrayLike, qd: ArrayLike) -> float:
        """Kinetic energy 0.5 qd^T M(q) qd in J."""
        q, qd = self._check_q(q), self._check_qd(qd)
        return float(self._pin.computeKineticEnergy(self._model, self._data, q, qd))

    def potential_energy(self, q: ArrayLike) -> float:
        """Gravitational potential energy in J (zero with every mass at height 0)."""
        q = self._check_q(q)
        return float(self._pin.computePotentialEnergy(self._model, self._data, q))

    def link_points(self, q: ArrayLike) -> NDArray[np.float64]:
        """World positions of the joints and the end-effector, shape (n + 1, 3).

        Row ``i`` is the origin of joint ``i``; the last row is the
        end-effector frame.  Used to draw the arm.
        """
        q = self._check_q(q)
        pin = self._pin
        pin.forwardKinematics(self._model, self._data, q)
        pin.updateFramePlacements(self._model, self._data)
        pts = [np.array(self._data.oMi[j].translation) for j in range(1, self._model.njoints)]
        pts.append(np.array(self._data.oMf[self._frame_id].translation))
        return np.array(pts)

    # --------------------------------------------------- fused and batched terms
    def _state_terms(self, q: NDArray[np.float64], qd: NDArray[np.float64]):
        """M, C, G, J, jdot_qdot and x at one validated state, in one pass.

        The same pinocchio calls as :meth:`mass_matrix`, :meth:`coriolis`,
        :meth:`gravity_torque`, :meth:`jacobian`, :meth:`jdot_qdot` and
        :meth:`position` (so the same numbers), without validating six times
        or running forward kinematics three times.
        """
        pin, model, data, fid = self._pin, self._model, self._data, self._frame_id
        axes = self._axes_list
        # Classical acceleration first: the calls below overwrite data.v and data.a.
        pin.forwardKinematics(model, data, q, qd, self._zeros)
        jdq = pin.getFrameClassicalAcceleration(model, data, fid, self._lwa).linear[axes].copy()
        x = pin.updateFramePlacement(model, data, fid).translation[axes].copy()  # = data.oMf[fid]
        J6 = pin.computeFrameJacobian(model, data, q, fid, self._lwa).reshape(6, self.n)
        J = J6[:3][axes].copy()  # reshaped: a one-joint arm gets a (6,) vector from pinocchio
        M = np.array(pin.crba(model, data, q))
        M[self._lower] = M.T[self._lower]  # = np.triu(M) + np.triu(M, 1).T, a fifth of the cost
        G = np.array(pin.computeGeneralizedGravity(model, data, q))
        C = np.array(pin.nonLinearEffects(model, data, q, qd)) - G
        return M, C, G, J, jdq, x

    def batch_terms(self, Q: ArrayLike, QD: ArrayLike | None = None) -> BatchTerms:
        """M, C, G, J, J_dot qd and x at N states, stacked.

        The loop over states runs here, calling pinocchio per state and writing
        into preallocated arrays; the results equal those of the single-state
        methods.

        Parameters
        ----------
        Q : (N, n) array_like
            Joint positions, one state per row.
        QD : (N, n) array_like, optional
            Joint velocities; zero by default.

        Returns
        -------
        BatchTerms
        """
        Q = check_matrix("Q", Q, (None, self.n))
        QD = np.zeros_like(Q) if QD is None else check_matrix("QD", QD, (None, self.n))
        if QD.shape != Q.shape:
            raise ValueError(f"QD must have the shape of Q {Q.shape}, got {QD.shape}")
        N, n, m = Q.shape[0], self.n, self.m
        M = np.empty((N, n, n))
        C = np.empty((N, n))
        G = np.empty((N, n))
        J = np.empty((N, m, n))
        jdq = np.empty((N, m))
        x = np.empty((N, m))
        pin, model, data, fid, lwa = self._pin, self._model, self._data, self._frame_id, self._lwa
        axes, zeros = self._axes_list, self._zeros
        fk, classical = pin.forwardKinematics, pin.getFrameClassicalAcceleration
        place, jac = pin.updateFramePlacement, pin.computeFrameJacobian
        crba, grav, nle = pin.crba, pin.computeGeneralizedGravity, pin.nonLinearEffects
        oMf = data.oMf
        for i in range(N):
            q, qd = Q[i], QD[i]
            fk(model, data, q, qd, zeros)
            jdq[i] = classical(model, data, fid, lwa).linear[axes]
            place(model, data, fid)
            x[i] = oMf[fid].translation[axes]
            J[i] = jac(model, data, q, fid, lwa).reshape(6, n)[:3][axes]  # (6,) when n = 1
            M[i] = crba(model, data, q)
            G[i] = grav(model, data, q)
            C[i] = nle(model, data, q, qd)
        iu = np.triu_indices(n, 1)
        M[:, iu[1], iu[0]] = M[:, iu[0], iu[1]]  # crba fills the upper triangle
        C -= G
        return BatchTerms(Q.copy(), QD.copy(), M, C, G, J, jdq, x)

    # ---------------------------------------------------------------- misc
    def with_limits(
        self,
        tau_limits: ArrayLike | None = None,
        *,
        tau_min: ArrayLike | None = None,
        tau_max: ArrayLike | None = None,
    ) -> Robot:
        """The same robot with other torque limits."""
        lo, hi = check_torque_limits(self.n, tau_limits, tau_min=tau_min, tau_max=tau_max)
        params = list(self._description.params)
        params[3], params[4] = tuple(lo), tuple(hi)
        return _rebuild(_Description(self._description.kind, tuple(params)))

    def with_gravity(self, gravity: float) -> Robot:
        """The same robot under another gravitational acceleration (m/s^2)."""
        try:
            g = float(gravity)
        except (TypeError, ValueError):
            raise ValueError(f"gravity must be a number in m/s^2, got {gravity!r}") from None
        params = list(self._description.params)
        params[5] = g
        return _rebuild(_Description(self._description.kind, tuple(params)))

    @property
    def tau_limits(self) -> NDArray[np.float64]:
        """Half-ranges of the torque limits, the diagonal of L in Eq. (9), shape (n,)."""
        return 0.5 * (self.tau_max - self.tau_min)

    @property
    def symmetric_limits(self) -> bool:
        """True when tau_min == -tau_max."""
        return bool(np.allclose(self.tau_min, -self.tau_max))

    def __repr__(self) -> str:
        return (
            f"Robot(name={self.name!r}, n={self.n}, m={self.m}, frame={self.frame!r}, "
            f"gravity={self.gravity:g})"
        )

    def _thread_copy(self) -> Robot:
        """The same robot with its own pinocchio Data, for use from another thread.

        pinocchio's Data is scratch space that every call writes; threads that
        share one Robot must each use a copy (the Model is shared, read-only).
        """
        clone = object.__new__(type(self))
        clone.__dict__.update(self.__dict__)
        clone._data = self._model.createData()
        return clone

    def __reduce__(self):
        # pinocchio models do not pickle reliably; rebuild from the description.
        return (_rebuild, (self._description,))


def _rebuild(description: _Description) -> Robot:
    if description.kind == "planar":
        lengths, masses, payload, tau_lo, tau_hi, gravity, name = description.params
        return planar_chain(
            lengths,
            masses,
            payload=payload,
            tau_min=tau_lo,
            tau_max=tau_hi,
            gravity=gravity,
            name=name,
        )
    path, frame, axes, tau_lo, tau_hi, gravity, locked, name = description.params
    return Robot.from_urdf(
        path,
        frame,
        axes=axes,
        tau_min=tau_lo,
        tau_max=tau_hi,
        gravity=gravity,
        locked_joints=locked,
        name=name,
    )


def _set_gravity(model, gravity: float, axis: int) -> None:
    try:
        g = float(gravity)
    except (TypeError, ValueError):
        raise ValueError(f"gravity must be a number in m/s^2, got {gravity!r}") from None
    if not np.isfinite(g) or g < 0:
        raise ValueError(f"gravity must be a finite non-negative number, got {gravity!r}")
    vec = np.zeros(3)
    vec[axis] = -g
    model.gravity.linear = vec


def planar_chain(
    lengths: ArrayLike,
    masses: ArrayLike,
    *,
    payload: float = 0.0,
    tau_limits: ArrayLike | None = None,
    tau_min: ArrayLike | None = None,
    tau_max: ArrayLike | None = None,
    gravity: float = STANDARD_GRAVITY,
    name: str | None = None,
) -> Robot:
    """Build a planar serial chain of uniform rods with revolute joints.

    Link ``i`` is a rod of length ``lengths[i]`` and mass ``masses[i]`` with
    its centre of mass at its midpoint and moment of inertia m l^2 / 12 about
    it.  All joint axes are along +z; gravity acts along -y.  The
    end-effector frame ``"tip"`` sits at the end of the last link, where an
    optional point ``payload`` (kg) is attached.  The task space is the planar
    position (x, y), so ``m = 2``.

    Parameters
    ----------
    lengths, masses : (n,) array_like
        Link lengths in m and masses in kg; all positive.
    payload : float, default 0
        Point mass at the tip in kg; non-negative.
    tau_limits : (n,) array_like, optional
        Symmetric torque limits in N m.  Required unless ``tau_min``/``tau_max`` are given.
    tau_min, tau_max : (n,) array_like, optional
        Asymmetric torque limits, keyword-only pair.
    gravity : float, default 9.81
        Gravitational acceleration in m/s^2 (acting along -y).
    name : str, optional

    Returns
    -------
    Robot

    Examples
    --------
    >>> arm = planar_chain([1.0, 0.5], [2.0, 1.0], tau_limits=[50, 10])
    >>> arm.n, arm.m
    (2, 2)
    """
    pin = _pin()
    lengths = check_vector("lengths", lengths)
    masses = check_vector("masses", masses, lengths.size)
    if lengths.size == 0:
        raise ValueError("lengths must have at least one entry")
    if np.any(lengths <= 0):
        raise ValueError(f"lengths must be positive, got {lengths.tolist()}")
    if np.any(masses <= 0):
        raise ValueError(f"masses must be positive, got {masses.tolist()}")
    payload = float(payload)
    if not np.isfinite(payload) or payload < 0:
        raise ValueError(f"payload must be a finite non-negative mass in kg, got {payload!r}")
    n = lengths.size
    lo, hi = check_torque_limits(n, tau_limits, tau_min=tau_min, tau_max=tau_max)

    model = pin.Model()
    model.name = name or f"planar{n}"
    parent = 0
    placement = pin.SE3.Identity()
    for i, (length, mass) in enumerate(zip(lengths, masses)):
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i + 1}")
        # Uniform rod along the link's x axis: I = m l^2 / 12 about y and z at the COM.
        rod_inertia = np.diag([0.0, mass * length**2 / 12.0, mass * length**2 / 12.0])
        inertia = pin.Inertia(mass, np.array([length / 2.0, 0.0, 0.0]), rod_inertia)
        if i == n - 1 and payload > 0:
            inertia = inertia + pin.Inertia(payload, np.array([length, 0.0, 0.0]), np.zeros((3, 3)))
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
        model.addJointFrame(jid)
        model.effortLimit[i] = hi[i]
        parent = jid
        placement = pin.SE3(np.eye(3), np.array([length, 0.0, 0.0]))
    model.addFrame(pin.Frame("tip", parent, 0, placement, pin.FrameType.OP_FRAME))
    _set_gravity(model, gravity, axis=1)
    desc = _Description(
        "planar",
        (tuple(lengths), tuple(masses), payload, tuple(lo), tuple(hi), float(gravity), name),
    )
    robot = Robot(
        model,
        "tip",
        name=model.name,
        axes=(0, 1),
        tau_min=lo,
        tau_max=hi,
        planar=True,
        description=desc,
    )
    robot.lengths = lengths.copy()
    robot.masses = masses.copy()
    robot.payload = payload
    return robot


def chiacchio3(*, gravity: float = STANDARD_GRAVITY, payload: float = 0.0) -> Robot:
    """The planar three-link arm of Chiacchio used throughout the paper (Section III).

    Uniform rods of lengths 1.0/0.8/0.5 m and masses 4.0/2.0/0.6 kg, torque
    limits L = diag(100, 30, 4) N m, gravity along -y, end-effector at the tip
    of link 3, task space the planar position (m = 2).

    Parameters
    ----------
    gravity : float, default 9.81
        Gravitational acceleration in m/s^2.
    payload : float, default 0
        Point mass at the tip in kg (case study C uses 6.5).

    Examples
    --------
    >>> arm = chiacchio3()
    >>> arm.n, arm.m, arm.tau_max.tolist()
    (3, 2, [100.0, 30.0, 4.0])
    """
    return planar_chain(
        CHIACCHIO3_LENGTHS,
        CHIACCHIO3_MASSES,
        payload=payload,
        tau_limits=CHIACCHIO3_TAU_LIMITS,
        gravity=gravity,
        name="chiacchio3",
    )


@dataclass(frozen=True)
class _ExampleArm:
    """A fixed-base arm shipped by the ``example-robot-data`` package."""

    urdf: str  # path below example-robot-data's robots/ folder
    frame: str  # default end-effector frame
    locked: tuple[str, ...] = ()  # joints that are not part of the arm (gripper fingers)


_EXAMPLE_ARMS = {
    "panda": _ExampleArm(
        "panda_description/urdf/panda.urdf",
        "panda_hand_tcp",
        ("panda_finger_joint1", "panda_finger_joint2"),
    ),
    "ur5": _ExampleArm("ur_description/urdf/ur5_robot.urdf", "tool0"),
    "ur10": _ExampleArm("ur_description/urdf/ur10_robot.urdf", "tool0"),
    "xarm7": _ExampleArm("xarm_description/urdf/xarm7.urdf", "link_eef"),
}

_NAMED_ROBOTS = {
    "chiacchio3": "the paper's planar three-link arm (Section III)",
    "panda": "Franka Emika Panda, 7 arm joints (fingers locked), frame panda_hand_tcp [robots]",
    "ur5": "Universal Robots UR5, 6 joints, frame tool0 [robots]",
    "ur10": "Universal Robots UR10, 6 joints, frame tool0 [robots]",
    "xarm7": "UFACTORY xArm7, 7 joints, frame link_eef [robots]",
}

_ROBOTS_EXTRA_HINT = "install the optional extra: pip install 'dynmanip[robots]'"


@functools.lru_cache(maxsize=1)
def example_robot_data_dir() -> str:
    """The ``robots`` folder of the installed ``example-robot-data`` package.

    Found without network access: from the package's Python module where it
    ships one (``example_robot_data.path``, releases up to 4.x), otherwise
    from the files the installed distribution lists (``cmeel.prefix/share/
    example-robot-data/robots`` in the cmeel wheels).

    Raises
    ------
    RobotModelError
        If the package is not installed.
    """
    try:
        from example_robot_data.path import EXAMPLE_ROBOT_DATA_MODEL_DIR  # type: ignore

        if os.path.isdir(EXAMPLE_ROBOT_DATA_MODEL_DIR):
            return str(EXAMPLE_ROBOT_DATA_MODEL_DIR)
    except ImportError:
        pass
    from importlib import metadata

    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        raise RobotModelError(
            f"the named arms need the example-robot-data package; {_ROBOTS_EXTRA_HINT}"
        ) from None
    marker = "share/example-robot-data/robots/"
    for file in dist.files or ():
        text = str(file).replace("\\", "/")
        if marker in text:
            root = text[: text.index(marker) + len(marker)]
            path = str(dist.locate_file(root))
            if os.path.isdir(path):
                return path
    raise RobotModelError(
        "example-robot-data is installed but ships no robots/ folder; "
        f"reinstall it ({_ROBOTS_EXTRA_HINT})"
    )


def _example_arm(name: str, gravity: float, payload: float) -> Robot:
    spec = _EXAMPLE_ARMS[name]
    if payload:
        raise RobotModelError(
            f"payload applies to the planar arms; {name} takes its inertias from its URDF"
        )
    path = os.path.join(example_robot_data_dir(), spec.urdf)
    return Robot.from_urdf(path, spec.frame, gravity=gravity, locked_joints=spec.locked, name=name)


def robot_names() -> list[str]:
    """Names accepted by :func:`load_robot`."""
    return sorted(_NAMED_ROBOTS)


def describe_robots() -> dict[str, str]:
    """Named robots with a one-line description each."""
    return dict(sorted(_NAMED_ROBOTS.items()))


def load_robot(name: str, *, gravity: float = STANDARD_GRAVITY, payload: float = 0.0) -> Robot:
    """A robot by name (see :func:`robot_names`).

    ``"chiacchio3"`` is built in.  The standard arms (``"panda"``, ``"ur5"``,
    ``"ur10"``, ``"xarm7"``) come from the URDFs of the ``example-robot-data``
    package (``pip install 'dynmanip[robots]'``), with the URDF's effort
    limits as torque limits, gravity along -z and only the arm's joints (the
    Panda's fingers are locked at their neutral position).

    Parameters
    ----------
    name : str
        E.g. ``"chiacchio3"`` or ``"panda"``.
    gravity : float, default 9.81
        Gravitational acceleration in m/s^2.
    payload : float, default 0
        Point payload at the tip in kg (planar arms only).

    Returns
    -------
    Robot

    Raises
    ------
    RobotModelError
        For an unknown name, or a standard arm without example-robot-data.
    """
    if name == "chiacchio3":
        return chiacchio3(gravity=gravity, payload=payload)
    if name in _EXAMPLE_ARMS:
        return _example_arm(name, gravity, payload)
    known = ", ".join(robot_names())
    raise RobotModelError(f"unknown robot {name!r}; known robots: {known} (or use --urdf)")
