"""The one adapter around pinocchio: :class:`Robot`.

Together with :mod:`._models` (which builds the pinocchio models and is the
only module that imports :mod:`pinocchio`), this is the only code of dynmanip
that calls pinocchio.  Everything else works on the plain arrays a
:class:`Robot` returns (``M``, ``C``, ``G``, ``J``, ``jdot_qdot``), so the
geometry can be tested and reused without a robot model.

Conventions
-----------
The task vector is any subset of the six components of the end-effector
frame's motion described in :mod:`._task`; J, ``jdot_qdot`` (the frame's
*classical* acceleration at zero joint acceleration, so that Eq. (3) holds:
``x_dd = J q_dd + jdot_qdot``) and ``x`` are the matching rows of pinocchio's
``LOCAL_WORLD_ALIGNED`` quantities.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._records import build
from .._validation import check_number, check_states, check_torque_limits, check_vector
from ..actuators import ActuatorModel, actuator_model
from ..dynamics import BatchTerms
from ._actuation import Actuated, as_build, resolve_actuators, urdf_qd_limits
from ._frame import FrameKinematics
from ._models import (
    RobotModelError,
    effort_limits,
    frame_index,
    joint_names,
    pinocchio,
    set_gravity,
    urdf_model,
)
from ._task import AXIS_NAMES, LINEAR_AXES, check_task_scale, parse_axes

__all__ = ["Robot", "RobotModelError", "STANDARD_GRAVITY"]

STANDARD_GRAVITY = 9.81
"""Default gravitational acceleration in m/s^2."""


def _read_only(values) -> NDArray[np.float64]:
    arr = np.array(values, dtype=float)
    arr.flags.writeable = False
    return arr


class Robot(Actuated, FrameKinematics):
    """A serial arm with a task frame and actuator torque limits (pinocchio underneath).

    Satisfies :class:`~dynmanip.robot.RobotModel`.  Do not construct directly;
    use :meth:`Robot.from_urdf`, :func:`~dynmanip.robot.planar_chain`,
    :func:`~dynmanip.robot.chiacchio3` or :func:`~dynmanip.robot.load_robot`.
    A Robot may be used from several threads at once (each thread gets its own
    pinocchio ``Data``) and pickles by rebuilding from its description.

    Attributes
    ----------
    name : str
        Human-readable name (``"chiacchio3"``, the URDF's robot name, ...).
    n : int
        Number of joints (degrees of freedom).
    m : int
        Task-space dimension.
    tau_min, tau_max : (n,) ndarray
        Actuator torque limits in N m (N for prismatic joints).
    actuators : ActuatorModel
        Torque-speed lines, friction, joint-speed limits (:mod:`dynmanip.actuators`).
    frame : str
        Name of the end-effector frame.
    axes : tuple of int
        Task components as indices into :data:`AXIS_NAMES` (0, 1, 2 for the
        linear x, y, z; 3, 4, 5 for the angular rx, ry, rz).
    task_axes : tuple of str
        Their names, e.g. ``("x", "z")`` or ``("x", "y", "z", "rz")``.
    task_scale : (m,) ndarray or None
        Per-component weights under which the acceleration radius r* and the
        signed margin are measured (``y = task_scale * x``); None measures
        them in the task's own units, which a task mixing linear (m/s^2) and
        angular (rad/s^2) components does not have (r* is then undefined).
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
        build: dict[str, Any],
        task_scale: ArrayLike | None = None,
        actuators: ActuatorModel | None = None,
    ) -> None:
        pin = pinocchio()
        frame_id = frame_index(model, frame)
        if model.nq != model.nv:
            raise RobotModelError(
                "only joints with one position coordinate per velocity (revolute, prismatic, "
                f"continuous) are supported; this model has nq={model.nq}, nv={model.nv}"
            )
        self._model = model
        self._local = threading.local()
        self._frame_id = frame_id
        self._pin = pin
        self._build = dict(build)
        self.name = name
        self.frame = frame
        self.axes = tuple(axes)
        self.task_axes = tuple(AXIS_NAMES[a] for a in self.axes)
        self.n = int(model.nv)
        self.m = len(self.axes)
        scale = check_task_scale(task_scale, self.m)
        self.task_scale = None if scale is None else _read_only(scale)
        self._tau_min = _read_only(tau_min)
        self._tau_max = _read_only(tau_max)
        self._actuators = actuator_model(self.n) if actuators is None else actuators
        self.gravity = float(np.hypot.reduce(model.gravity.linear))  # no overflow at 1e308
        self.joint_names = joint_names(model)
        lower = np.array(model.lowerPositionLimit, dtype=float)
        upper = np.array(model.upperPositionLimit, dtype=float)
        # pinocchio marks "no limit" with huge finite numbers; report them as infinite.
        lower[lower < -1e10] = -np.inf
        upper[upper > 1e10] = np.inf
        self.q_min, self.q_max = lower, upper
        # rows of pinocchio's 6-vectors (linear, angular): a slice when the task axes are the
        # leading ones (no fancy-index copy per call)
        m = len(self.axes)
        self._rows = slice(0, m) if self.axes == tuple(range(m)) else list(self.axes)
        self._linear = all(a in LINEAR_AXES for a in self.axes)
        self._zeros = np.zeros(self.n)
        self._lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

    @property
    def tau_min(self) -> NDArray[np.float64]:
        """Lower torque limits (n,) in N m; read-only: change with :meth:`with_limits`."""
        return self._tau_min

    @property
    def tau_max(self) -> NDArray[np.float64]:
        """Upper torque limits (n,) in N m; read-only: change with :meth:`with_limits`."""
        return self._tau_max

    @property
    def _data(self):
        """This thread's pinocchio Data (scratch space every call writes)."""
        try:
            return self._local.data
        except AttributeError:
            data = self._local.data = self._model.createData()
            return data

    @property
    def _pool(self):
        """This thread's ``pinocchio.ModelPool`` of one model, for its batched RNEA."""
        try:
            return self._local.pool
        except AttributeError:
            pool = self._local.pool = self._pin.ModelPool(self._model, 1)
            return pool

    # ------------------------------------------------------------------ builders
    @classmethod
    def from_urdf(
        cls,
        path: str | os.PathLike,
        frame: str,
        *,
        axes: str | Sequence[int | str] = "xyz",
        tau_limits: ArrayLike | None = None,
        tau_min: ArrayLike | None = None,
        tau_max: ArrayLike | None = None,
        gravity: float = STANDARD_GRAVITY,
        locked_joints: Sequence[str] = (),
        name: str | None = None,
        allow_invalid_inertia: bool = False,
        task_scale: ArrayLike | None = None,
        no_load_speed: ArrayLike | None = None,
        viscous: ArrayLike | None = None,
        coulomb: ArrayLike | None = None,
        qd_limits: ArrayLike | None = None,
    ) -> Robot:
        """Load a fixed-base arm from a URDF file.

        The file is checked before it is used: numbers that do not parse and
        physically impossible inertias are refused, ``continuous`` joints are
        unbounded revolute joints, ``mimic`` joints follow their leader (the
        arm has one joint per leader), and a ``floating``/``planar`` base must
        be locked.  When a link and a joint share the name ``frame``, the task
        frame is the link.

        Parameters
        ----------
        path : path-like
            URDF file.
        frame : str
            Name of the end-effector frame (a link or joint name in the URDF;
            the link when both have that name).
        axes : str or sequence, default "xyz"
            Task components (see :func:`parse_axes`): any of the frame's
            linear ``x, y, z`` and angular ``rx, ry, rz`` accelerations in
            world-aligned axes, e.g. ``"x,y,z,rx,ry,rz"`` for the full 6-D task.
        tau_limits : (n,) array_like, optional
            Symmetric torque limits; by default the URDF ``effort`` limits.
        tau_min, tau_max : (n,) array_like, optional
            Asymmetric torque limits, keyword-only pair.
        gravity : float, default 9.81
            Gravitational acceleration along world -z, in m/s^2.
        locked_joints : sequence of str
            Joints removed from the chain and held at their neutral position
            (e.g. the fingers of a gripper, or a floating base); locking a
            leader also locks the joints that mimic it.
        name : str, optional
            Overrides the URDF robot name.
        allow_invalid_inertia : bool, default False
            Load inertias that are not positive semi-definite or violate the
            triangle inequality instead of refusing the file.
        task_scale : (m,) array_like, optional
            Positive per-component weights for r* and the margin (see
            :attr:`task_scale`); needed for r* on a mixed linear-angular task.
        no_load_speed, viscous, coulomb, qd_limits : float or (n,) array_like, optional
            The actuator model (:func:`~dynmanip.actuators.actuator_model`): motor
            torque-speed lines, friction and joint-speed limits; ``qd_limits`` by
            default from the URDF ``velocity`` limits (none where 0 or absent).

        Raises
        ------
        RobotModelError
            If the file cannot be read, parsed or trusted (see
            :func:`~dynmanip.robot._urdf.read_urdf`), the frame does not exist,
            a joint has no usable effort limit or moves no mass, or the base
            is not fixed.
        """
        path = os.fspath(path)
        if isinstance(locked_joints, str):
            raise RobotModelError(
                f"locked_joints must be a sequence of joint names, got the string {locked_joints!r}"
            )
        if not isinstance(frame, str) or not frame:
            raise RobotModelError(f"frame must be the name of a URDF link or joint, got {frame!r}")
        model = urdf_model(path, locked_joints, allow_invalid_inertia=allow_invalid_inertia)
        g = set_gravity(model, gravity, axis=2)
        if tau_limits is None and tau_min is None and tau_max is None:
            tau_limits = effort_limits(model)
        lo, hi = check_torque_limits(model.nv, tau_limits, tau_min=tau_min, tau_max=tau_max)
        axes_idx = parse_axes(axes)
        scale = check_task_scale(task_scale, len(axes_idx))
        if qd_limits is None:
            qd_limits = urdf_qd_limits(model)
        act = resolve_actuators(
            model.nv, lo, hi, no_load_speed=no_load_speed, viscous=viscous, coulomb=coulomb,
            qd_limits=qd_limits,
        )  # fmt: skip
        build = {
            "path": path,
            "frame": frame,
            "axes": axes_idx,
            "tau_min": tuple(lo),
            "tau_max": tuple(hi),
            "gravity": g,
            "locked_joints": tuple(locked_joints),
            "name": name,
            "allow_invalid_inertia": bool(allow_invalid_inertia),
            "task_scale": None if scale is None else tuple(scale),
            **as_build(act),
        }
        return cls(
            model,
            frame,
            name=name or model.name,
            axes=axes_idx,
            tau_min=lo,
            tau_max=hi,
            build=build,
            task_scale=scale,
            actuators=act,
        )

    @classmethod
    def _rebuild(cls, build: dict[str, Any]) -> Robot:
        """The robot described by ``build`` (the keywords of its builder)."""
        return cls.from_urdf(**build)

    def _rebuilt(self, **changes) -> Robot:
        return type(self)._rebuild({**self._build, **changes})

    def __reduce__(self):
        # pinocchio models do not pickle reliably; rebuild from the description.
        return (type(self)._rebuild, (self._build,))

    def with_limits(
        self,
        tau_limits: ArrayLike | None = None,
        *,
        tau_min: ArrayLike | None = None,
        tau_max: ArrayLike | None = None,
    ) -> Robot:
        """The same robot with other torque limits."""
        lo, hi = check_torque_limits(self.n, tau_limits, tau_min=tau_min, tau_max=tau_max)
        return self._rebuilt(tau_min=tuple(lo), tau_max=tuple(hi))

    def with_task_scale(self, task_scale: ArrayLike | None) -> Robot:
        """The same robot with other weights for r* (None: the task's own units)."""
        scale = check_task_scale(task_scale, self.m)
        return self._rebuilt(task_scale=None if scale is None else tuple(scale))

    def with_gravity(self, gravity: float) -> Robot:
        """The same robot under another gravitational acceleration (m/s^2)."""
        return self._rebuilt(gravity=check_number("gravity", gravity, minimum=0, unit="m/s^2"))

    @property
    def pinocchio_model(self):
        """The underlying ``pinocchio.Model`` (read it; do not change it)."""
        return self._model

    @property
    def frame_id(self) -> int:
        """Index of the end-effector frame in :attr:`pinocchio_model`."""
        return int(self._frame_id)

    @property
    def urdf_path(self) -> str | None:
        """The URDF file this robot was loaded from (None for a model built in code)."""
        path = self._build.get("path")
        return None if path is None else str(path)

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
            f"{type(self).__name__}(name={self.name!r}, n={self.n}, m={self.m}, "
            f"frame={self.frame!r}, gravity={self.gravity:g})"
        )

    # ------------------------------------------------------------- dynamics
    def batch_terms(
        self, Q: ArrayLike, QD: ArrayLike | None = None, *, check_input: bool = True
    ) -> BatchTerms:
        """M, C, G, J, J_dot qd and x at N states, stacked.

        The loop over states runs here, calling pinocchio per state and writing
        into preallocated arrays.

        Parameters
        ----------
        Q : (N, n) array_like
            Joint positions, one state per row.
        QD : (N, n) array_like, optional
            Joint velocities; zero by default.
        check_input : bool, default True
            False promises finite float64 ``(N, n)`` arrays (as after
            :func:`~dynmanip._validation.check_states`) and skips their checks.

        Returns
        -------
        BatchTerms
        """
        if check_input or QD is None:
            Q, QD = check_states(self.n, Q, QD)
        N, n, m = Q.shape[0], self.n, self.m
        M = np.empty((N, n, n))
        J = np.empty((N, m, n))
        jdq = np.empty((N, m))
        x = np.empty((N, m))
        pin, model, data, fid, lwa = self._pin, self._model, self._data, self._frame_id, self._lwa
        rows, zeros, linear = self._rows, self._zeros, self._linear
        fk, classical = pin.forwardKinematics, pin.getFrameClassicalAcceleration
        place, jac = pin.updateFramePlacement, pin.getFrameJacobian
        crba, world = pin.crba, pin.Convention.WORLD
        # C + G and G: RNEA at qdd = 0 and at rest -- for a stack in two batched calls after
        # the loop, for a few states in the loop (the generalized gravity is RNEA at rest, bit
        # for bit); RNEA does not leave the placements the classical acceleration needs.
        few = N <= 4
        if few:
            C, G = np.empty((N, n)), np.empty((N, n))
            rnea, gravity = pin.rnea, pin.computeGeneralizedGravity
        for i in range(N):
            q = Q[i]
            # Classical acceleration first: crba overwrites data.a; it leaves oMi and J
            # (the joint Jacobians) for the frame Jacobian and placement, and fills all of M.
            fk(model, data, q, QD[i], zeros)
            jdq[i] = classical(model, data, fid, lwa).vector[rows]
            M[i] = crba(model, data, q, world)
            J[i] = jac(model, data, fid, lwa).reshape(6, n)[rows]  # (6,) when n = 1
            placement = place(model, data, fid)
            x[i] = placement.translation[rows] if linear else self._pose(placement)[rows]
            if few:
                C[i] = rnea(model, data, q, QD[i], zeros)
                G[i] = gravity(model, data, q)
        if not few:  # into the transposes of (N, n) arrays: the (n, N) columns pinocchio wants
            C, G = np.empty((N, n)), np.empty((N, n))
            rest = np.zeros((n, N), order="F")
            pin.rneaInParallel(1, self._pool, Q.T, QD.T, rest, C.T)
            pin.rneaInParallel(1, self._pool, Q.T, rest, rest, G.T)
        with np.errstate(invalid="ignore"):  # inf - inf where G overflows: check_terms names it
            C -= G
        return build(BatchTerms, q=Q, qd=QD, M=M, C=C, G=G, J=J, jdot_qdot=jdq, x=x)

    def _q(self, q: ArrayLike) -> NDArray[np.float64]:
        return check_vector("q", q, self.n)

    def _qd(self, qd: ArrayLike) -> NDArray[np.float64]:
        return check_vector("qd", qd, self.n)

    def mass_matrix(self, q: ArrayLike) -> NDArray[np.float64]:
        """Joint-space mass matrix M(q), shape (n, n), Eq. (1)."""
        M = self._pin.crba(self._model, self._data, self._q(q))
        return np.triu(M) + np.triu(M, 1).T

    def gravity_torque(self, q: ArrayLike) -> NDArray[np.float64]:
        """Gravity torque vector G(q), shape (n,), Eq. (1)."""
        return np.array(self._pin.computeGeneralizedGravity(self._model, self._data, self._q(q)))

    def coriolis(self, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]:
        """Coriolis and centrifugal torque vector C(q, qd), shape (n,), Eq. (1)."""
        q, qd = self._q(q), self._qd(qd)
        nle = self._pin.nonLinearEffects(self._model, self._data, q, qd)
        return np.array(nle) - self.gravity_torque(q)

    def forward_dynamics(
        self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike, *, check_input: bool = True
    ) -> NDArray[np.float64]:
        """Joint accelerations q_dd = M^-1 (tau - C - G), shape (n,).

        ``check_input=False`` skips the input checks for integrator inner loops:
        the caller then guarantees finite float64 arrays of shape (n,), and a
        call is about eight times cheaper.
        """
        if check_input:
            q, qd = self._q(q), self._qd(qd)
            tau = check_vector("tau", tau, self.n)
        return np.array(self._pin.aba(self._model, self._data, q, qd, tau))

    def kinetic_energy(self, q: ArrayLike, qd: ArrayLike, *, check_input: bool = True) -> float:
        """Kinetic energy 0.5 qd^T M(q) qd in J (``check_input`` as for forward_dynamics)."""
        if check_input:
            q, qd = self._q(q), self._qd(qd)
        return float(self._pin.computeKineticEnergy(self._model, self._data, q, qd))

    def potential_energy(self, q: ArrayLike, *, check_input: bool = True) -> float:
        """Gravitational potential energy in J (zero with every mass at height 0)."""
        if check_input:
            q = self._q(q)
        return float(self._pin.computePotentialEnergy(self._model, self._data, q))
