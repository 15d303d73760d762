"""How a robot carries its :class:`~dynmanip.actuators.ActuatorModel` (as it carries its limits).

:class:`Actuated` gives :class:`~dynmanip.robot.Robot` its ``actuators``
attribute and :meth:`Actuated.with_actuators`; :func:`actuators_of` reads the
model of any :class:`~dynmanip.robot.RobotModel` (ideal when it has none).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..actuators import ActuatorModel, actuator_model

__all__ = [
    "Actuated",
    "actuators_of",
    "as_build",
    "resolve_actuators",
    "urdf_qd_limits",
]


def urdf_qd_limits(model) -> NDArray[np.float64]:
    """The ``velocity`` limits of a model read from a URDF, (nv,) rad/s; inf where unknown.

    URDF writers mark "unknown" with 0 (and dynmanip writes 0 for ``continuous``
    joints without a ``<limit>``); pinocchio marks "none" with huge numbers.
    """
    v = np.array(model.velocityLimit, dtype=float)
    return np.where((v > 0) & (v < 1e10) & np.isfinite(v), v, np.inf)


def resolve_actuators(
    n: int, tau_min: NDArray[np.float64], tau_max: NDArray[np.float64], **values
) -> ActuatorModel:
    """The validated model of the builders' keywords (None: ideal), checked against the limits."""
    model = actuator_model(n, **values)
    model.limits(np.zeros((1, n)), tau_min, tau_max)  # a motor line needs tau_min <= 0 <= tau_max
    return model


def as_build(model: ActuatorModel) -> dict:
    """The model as builder keywords (tuples, so that a rebuild gives the same model)."""
    return {key: tuple(values) for key, values in model.to_dict().items()}


class Actuated:
    """Mixin: the actuator model of a :class:`~dynmanip.robot.Robot`."""

    _actuators: ActuatorModel

    @property
    def actuators(self) -> ActuatorModel:
        """Torque-speed lines, friction and joint-speed limits (read-only; see
        :meth:`with_actuators`)."""
        return self._actuators

    def with_actuators(
        self,
        *,
        no_load_speed: ArrayLike | None = None,
        viscous: ArrayLike | None = None,
        coulomb: ArrayLike | None = None,
        qd_limits: ArrayLike | None = None,
    ):
        """The same robot with another actuator model; a keyword left out keeps its value.

        Each is one number (every joint) or one per joint:
        ``no_load_speed`` omega0 in rad/s (``inf``: no motor line), ``viscous``
        B in N m s/rad, ``coulomb`` F in N m, ``qd_limits`` in rad/s (``inf``:
        none).  See :mod:`dynmanip.actuators`.

        Examples
        --------
        >>> from dynmanip.robot import chiacchio3
        >>> arm = chiacchio3().with_actuators(no_load_speed=4.0, viscous=0.1)
        >>> arm.actuators.no_load_speed.tolist(), arm.actuators.coulomb.tolist()
        ([4.0, 4.0, 4.0], [0.0, 0.0, 0.0])
        """
        given = {"no_load_speed": no_load_speed, "viscous": viscous, "coulomb": coulomb}
        given["qd_limits"] = qd_limits
        current = self._actuators
        values = {k: getattr(current, k) if v is None else v for k, v in given.items()}
        model = resolve_actuators(self.n, self.tau_min, self.tau_max, **values)
        return self._rebuilt(**as_build(model))


def actuators_of(robot) -> ActuatorModel:
    """The actuator model of ``robot``: its ``actuators`` attribute, or ideal actuators.

    A model of your own may have an ``actuators`` attribute (an
    :class:`~dynmanip.actuators.ActuatorModel`); without one its actuators are
    the paper's (no torque-speed line, no friction, no speed limit).
    """
    model = getattr(robot, "actuators", None)
    if model is None:
        return actuator_model(robot.n)
    if not isinstance(model, ActuatorModel) or model.n != robot.n:
        raise ValueError(
            f"{robot.name}: actuators must be an ActuatorModel of {robot.n} joints, got {model!r}"
        )
    return model
