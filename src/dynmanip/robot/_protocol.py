"""The robot contract: what every analysis in dynmanip needs from a robot model.

:class:`RobotModel` is a :class:`typing.Protocol`.  :class:`~dynmanip.robot.Robot`
(pinocchio), the planar chains and any model of your own that has these
attributes and methods can be analysed, swept, searched and simulated; no
analysis reaches past them.  ``isinstance(obj, RobotModel)`` checks that the
names exist (not their signatures).

Bring your own model by providing ``batch_terms`` (the one dynamics entry
point) plus ``position`` and ``jacobian`` (kinematics, for the self-motion
search).  :class:`SimulatedRobot` adds what :func:`~dynmanip.simulation.simulate`
needs.
"""

from __future__ import annotations

from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import check_torque_limits
from ..dynamics import BatchTerms
from ._pinocchio import Robot
from ._task import check_task_scale, is_angular

__all__ = [
    "RadiusUnits",
    "RobotModel",
    "SimulatedRobot",
    "radius_units",
    "require_radius",
    "torque_limits",
]


@runtime_checkable
class RobotModel(Protocol):
    """A serial arm with a task frame and torque limits, as the analyses see it.

    Attributes
    ----------
    name : str
        Recorded in results.
    n, m : int
        Joints and task dimension.
    task_axes : tuple of str
        Names of the task components, e.g. ``("x", "y")``; used for CSV
        columns and plot labels.
    tau_min, tau_max : (n,) ndarray
        Torque limits, ``tau_min < tau_max``.
    q_min, q_max : (n,) ndarray
        Joint position limits (``-inf``/``inf`` where there are none).

    A model may also have ``actuators``, an
    :class:`~dynmanip.actuators.ActuatorModel` (motor torque-speed lines,
    friction, joint-speed limits); without it the actuators are ideal
    (:func:`~dynmanip.robot.actuators_of`).
    """

    name: str
    n: int
    m: int
    task_axes: tuple[str, ...]
    tau_min: NDArray[np.float64]
    tau_max: NDArray[np.float64]
    q_min: NDArray[np.float64]
    q_max: NDArray[np.float64]

    def batch_terms(
        self, Q: ArrayLike, QD: ArrayLike | None = None, *, check_input: bool = True
    ) -> BatchTerms:
        """M, C, G, J, J_dot qd and x at the states ``Q, QD (N, n)``, stacked.

        ``check_input=False`` promises finite float64 ``(N, n)`` arrays; a model
        may then skip its checks (or ignore the flag).
        """
        ...

    def position(self, q: ArrayLike) -> NDArray[np.float64]:
        """Task vector x(q), shape (m,)."""
        ...

    def jacobian(self, q: ArrayLike) -> NDArray[np.float64]:
        """Task Jacobian J(q), shape (m, n)."""
        ...


@runtime_checkable
class SimulatedRobot(RobotModel, Protocol):
    """A :class:`RobotModel` that can also be integrated forward in time.

    ``check_input=False`` promises finite float64 ``(n,)`` arrays, so a model
    may skip its checks in the integrator's inner loop (or ignore the flag).
    """

    def forward_dynamics(
        self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike, *, check_input: bool = True
    ) -> NDArray[np.float64]:
        """Joint accelerations M^-1 (tau - C - G), shape (n,)."""
        ...

    def kinetic_energy(self, q: ArrayLike, qd: ArrayLike, *, check_input: bool = True) -> float:
        """Kinetic energy in J."""
        ...

    def potential_energy(self, q: ArrayLike, *, check_input: bool = True) -> float:
        """Gravitational potential energy in J."""
        ...


def torque_limits(robot: RobotModel) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The torque limits ``(tau_min, tau_max)`` of a robot model, checked.

    A :class:`~dynmanip.robot.Robot` checked its limits when it was built and
    keeps them read-only, so they are returned as they are; any other model's
    are checked here (shapes, finite, ``tau_min < tau_max``).
    """
    if isinstance(robot, Robot):
        return robot.tau_min, robot.tau_max
    return check_torque_limits(robot.n, tau_min=robot.tau_min, tau_max=robot.tau_max)


class RadiusUnits(NamedTuple):
    """How the acceleration radius r* of a robot's task is measured.

    Attributes
    ----------
    scale : (m,) ndarray or None
        Per-component weights (``y = scale * x``), or None for the task's own
        units.
    undefined : str or None
        Why r* is undefined (a task mixing m/s^2 and rad/s^2 without
        weights), or None when it is defined.
    """

    scale: NDArray[np.float64] | None
    undefined: str | None


def radius_units(robot: RobotModel) -> RadiusUnits:
    """The weights of r* for ``robot`` (its optional ``task_scale``) and whether r* is defined.

    A task with both linear (``x, y, z``: m/s^2) and angular (``rx, ry, rz``:
    rad/s^2) components has no common unit, so a ball in it means nothing
    until the user weighs one against the other; r* is then undefined unless
    the robot has a ``task_scale``.  The polytope, its facets, the
    directional capability and the ellipsoid do not need one.  A
    :class:`~dynmanip.robot.Robot` checked its weights when it was built and
    keeps them read-only; any other model's are checked here.
    """
    if isinstance(robot, Robot):  # its axes and weights never change: measured once
        units = robot.__dict__.get("_radius_units")
        if units is None:
            units = robot.__dict__["_radius_units"] = _radius_units(
                robot.task_axes, robot.task_scale
            )
        return units
    return _radius_units(
        robot.task_axes, check_task_scale(getattr(robot, "task_scale", None), robot.m)
    )


def _radius_units(task_axes: tuple[str, ...], scale: NDArray[np.float64] | None) -> RadiusUnits:
    angular = [is_angular(name) for name in task_axes]
    if scale is None and any(angular) and not all(angular):
        axes = ",".join(task_axes)
        return RadiusUnits(
            None,
            f"r* is undefined on the task {axes}: it mixes m/s^2 and rad/s^2; give "
            "per-component weights to measure it in (task_scale=, --task-scale; e.g. 1 "
            "for linear and 0.1 for angular components counts 1 rad/s^2 as the 0.1 m/s^2 of "
            "a point 0.1 m away)",
        )
    return RadiusUnits(scale, None)


def require_radius(robot: RobotModel, what: str) -> RadiusUnits:
    """:func:`radius_units`, raising ``ValueError`` when r* (which ``what`` needs) is undefined."""
    units = radius_units(robot)
    if units.undefined is not None:
        raise ValueError(f"{what} needs r*, and {units.undefined}")
    return units
