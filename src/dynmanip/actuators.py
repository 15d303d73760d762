"""Real actuators: torque-speed lines, friction and joint-speed limits, on plain arrays.

The paper's torque box ``tau_min <= tau <= tau_max`` is that of ideal
actuators: the same torque at every speed.  An :class:`ActuatorModel` adds,
per joint,

* a **no-load speed** ``omega0`` (rad/s): a DC or brushless motor's available
  torque falls along its linear torque-speed line, so the box at the joint
  velocity ``qd`` is

  .. math:: \\tau_{max}(\\dot q) = \\tau_{max} \\min(1, 1 - \\dot q/\\omega_0), \\qquad
            \\tau_{min}(\\dot q) = \\tau_{min} \\min(1, 1 + \\dot q/\\omega_0)

  (for symmetric limits ``tau_max = -tau_min = tau_lim`` this is
  ``tau_lim min(1, 1 -+ qd/omega0)``).  The line is the one of each direction's
  peak torque, so a joint with a motor line needs ``tau_min <= 0 <= tau_max``.
  Below ``|qd| = omega0`` both limits keep their sign; beyond it the limit in
  the direction of motion crosses zero (the motor can only brake that way);
  where ``tau_max(qd) <= tau_min(qd)`` -- from ``|qd| = 2 omega0`` for
  symmetric limits -- no torque is available and the state is refused
  (:class:`~dynmanip._validation.StateError` naming the joint and its speed);
* **friction** ``tau_f = B qd + F sign(qd)`` (viscous ``B`` in N m s/rad,
  Coulomb ``F`` in N m), which the actuators must supply on top of the
  torque that accelerates the arm: the polytope becomes
  ``{J M^-1 (tau - C - G - tau_f) + J_dot qd}``, i.e. its centre moves by
  ``x_fric = -J M^-1 tau_f``;
* **joint-speed limits** ``qd_limits`` (rad/s), which do not change the
  polytope; a state beyond them is flagged in the analysis
  (``qd_within_limits``, ``over_speed_joints``).

``omega0 = inf``, ``B = F = 0`` and ``qd_limits = inf`` (the defaults) are the
ideal actuators of the paper, and every result is then exactly today's.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import StateError, as_real_array

__all__ = ["FIELDS", "ActuatorModel", "actuator_model", "ideal_actuators"]

FIELDS = ("no_load_speed", "viscous", "coulomb", "qd_limits")
"""The per-joint quantities of the model: its fields, and the builders' keywords."""


def _per_joint(name: str, value, n: int, *, default: float, infinite: bool, positive: bool):
    """``value`` as an (n,) float vector: None -> default, one number -> every joint."""
    if value is None:
        return np.full(n, default)
    arr = as_real_array(name, value)
    if arr.ndim == 0 or arr.size == 1 and arr.ndim == 1:
        arr = np.full(n, float(arr.reshape(-1)[0]))
    if arr.ndim != 1:
        raise ValueError(f"{name} must be one number or a vector, got shape {arr.shape}")
    if arr.shape[0] != n:
        raise ValueError(f"{name} must have 1 or {n} entries (one per joint), got {arr.shape[0]}")
    if np.isnan(arr).any() or (not infinite and not np.isfinite(arr).all()):
        what = "numbers (inf for none)" if infinite else "finite numbers"
        raise ValueError(f"{name} must contain only {what}, got {arr.tolist()}")
    bad = arr <= 0 if positive else arr < 0
    if bad.any():
        sign = "positive" if positive else "non-negative"
        raise ValueError(f"{name} must be {sign}, got {arr.tolist()}")
    return arr.astype(np.float64)


@dataclass(frozen=True, eq=False)
class ActuatorModel:
    """Per-joint torque-speed lines, friction and speed limits (see the module docstring).

    Build with :func:`actuator_model` (which validates); the fields are
    read-only (n,) arrays.

    Attributes
    ----------
    no_load_speed : (n,) ndarray
        omega0 in rad/s (m/s for prismatic joints); ``inf`` for no motor line.
    viscous : (n,) ndarray
        Viscous friction B in N m s/rad, >= 0.
    coulomb : (n,) ndarray
        Coulomb friction F in N m, >= 0.
    qd_limits : (n,) ndarray
        Joint-speed limits in rad/s; ``inf`` for none.
    """

    no_load_speed: NDArray[np.float64]
    viscous: NDArray[np.float64]
    coulomb: NDArray[np.float64]
    qd_limits: NDArray[np.float64]

    @functools.cached_property
    def n(self) -> int:
        """Number of joints."""
        return int(self.no_load_speed.shape[0])

    @functools.cached_property
    def has_motor_lines(self) -> bool:
        """True when some joint has a finite no-load speed."""
        return bool(np.isfinite(self.no_load_speed).any())

    @functools.cached_property
    def has_friction(self) -> bool:
        """True when some joint has viscous or Coulomb friction."""
        return bool(self.viscous.any() or self.coulomb.any())

    @functools.cached_property
    def ideal(self) -> bool:
        """No motor line and no friction: the polytope is the paper's (speed limits aside)."""
        return not (self.has_motor_lines or self.has_friction)

    def _qd(self, qd: ArrayLike) -> NDArray[np.float64]:
        QD = np.asarray(qd, dtype=np.float64)
        if QD.shape[-1:] != (self.n,):
            raise ValueError(f"qd must have {self.n} entries per state, got shape {QD.shape}")
        return QD

    def limits(
        self, qd: ArrayLike, tau_min: ArrayLike, tau_max: ArrayLike, *, empty: str = "raise"
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The torque box at the joint velocities ``qd (N, n)``: ``(tau_min(qd), tau_max(qd))``.

        Parameters
        ----------
        qd : (N, n) array_like
        tau_min, tau_max : (n,) array_like
            The peak limits (validated, ``tau_min < tau_max``).
        empty : {"raise", "brake"}
            What an empty box gives: a :class:`StateError` (an analysis: there
            is no polytope), or the box as it closed, the single torque of
            peak braking -- ``tau_min`` moving forwards, ``tau_max`` backwards
            (a simulation, whose speeds are reached rather than chosen).

        Returns
        -------
        tau_min, tau_max : (N, n) ndarray
            ``tau_max min(1, 1 - qd/omega0)`` and ``tau_min min(1, 1 + qd/omega0)``;
            the peak limits themselves (broadcast) without motor lines.

        Raises
        ------
        ValueError
            If a joint with a motor line has ``tau_min > 0`` or ``tau_max < 0``.
        StateError
            Naming the first state, joint (numbered from 1) and speed where the box is empty
            (``tau_max(qd) <= tau_min(qd)``: from ``|qd| = 2 omega0`` for
            symmetric limits).
        """
        QD = self._qd(qd)
        lo = np.asarray(tau_min, dtype=np.float64)
        hi = np.asarray(tau_max, dtype=np.float64)
        if not self.has_motor_lines:
            return np.broadcast_to(lo, QD.shape), np.broadcast_to(hi, QD.shape)
        lined = np.isfinite(self.no_load_speed)
        wrong = lined & ((lo > 0) | (hi < 0))
        if wrong.any():
            j = int(np.flatnonzero(wrong)[0])
            raise ValueError(
                f"joint {j + 1} has a torque-speed line (no_load_speed {self.no_load_speed[j]:g}) "
                f"but its limits [{lo[j]:g}, {hi[j]:g}] do not contain 0; the line scales the "
                "peak torque of each direction, so tau_min <= 0 <= tau_max is needed"
            )
        ratio = QD / self.no_load_speed  # 0 where omega0 = inf
        lo_qd = lo * np.minimum(1.0, 1.0 + ratio)
        hi_qd = hi * np.minimum(1.0, 1.0 - ratio)
        closed = hi_qd <= lo_qd
        if closed.any() and empty == "brake":
            brake = np.where(QD > 0, lo, hi) * np.ones_like(QD)
            return np.where(closed, brake, lo_qd), np.where(closed, brake, hi_qd)
        if closed.any():
            flat = closed.reshape(-1, self.n)
            i, j = (int(k) for k in np.argwhere(flat)[0])
            v = float(QD.reshape(-1, self.n)[i, j])
            w0 = float(self.no_load_speed[j])
            raise StateError(
                f"joint {j + 1} moves at qd = {v:g} rad/s, where its motor (no-load speed "
                f"{w0:g} rad/s) has no torque left: tau_max(qd) = "
                f"{float(hi_qd.reshape(-1, self.n)[i, j]):g} <= tau_min(qd) = "
                f"{float(lo_qd.reshape(-1, self.n)[i, j]):g} (the box is empty from "
                f"|qd| = {self.empty_speed(lo, hi)[j]:g} rad/s)",
                state=i,
                states=flat.shape[0],
            )
        return lo_qd, hi_qd

    def empty_speed(self, tau_min: ArrayLike, tau_max: ArrayLike) -> NDArray[np.float64]:
        """Per joint, the smallest ``|qd|`` where the box is empty, (n,) (inf without a line).

        ``omega0 (1 - tau_min / tau_max)`` moving forwards and ``omega0 (1 -
        tau_max / tau_min)`` backwards; ``2 omega0`` for symmetric limits.
        """
        lo = np.asarray(tau_min, dtype=np.float64)
        hi = np.asarray(tau_max, dtype=np.float64)
        w0 = self.no_load_speed
        with np.errstate(divide="ignore", invalid="ignore"):
            forward = np.where(hi > 0, w0 * (1.0 - lo / hi), 0.0)
            backward = np.where(lo < 0, w0 * (1.0 - hi / lo), 0.0)
        return np.where(np.isfinite(w0), np.minimum(forward, backward), np.inf)

    def friction(self, qd: ArrayLike) -> NDArray[np.float64]:
        """The friction torque ``B qd + F sign(qd)`` at ``qd (N, n)``, shape (N, n), N m."""
        QD = self._qd(qd)
        if not self.has_friction:
            return np.zeros(QD.shape)
        return self.viscous * QD + self.coulomb * np.sign(QD)

    @functools.cached_property
    def has_speed_limits(self) -> bool:
        """True when some joint has a finite speed limit."""
        return bool(np.isfinite(self.qd_limits).any())

    def over_speed(self, qd: ArrayLike) -> NDArray[np.bool_]:
        """Which joints of ``qd (N, n)`` exceed their speed limits, ``|qd| > qd_limits``, (N, n)."""
        QD = self._qd(qd)
        if not self.has_speed_limits:
            return np.zeros(QD.shape, dtype=bool)
        return np.greater(np.abs(QD), self.qd_limits)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, ActuatorModel):
            return NotImplemented
        return all(np.array_equal(getattr(self, k), getattr(other, k)) for k in FIELDS)

    __hash__ = None  # type: ignore[assignment]  # mutable-looking arrays: not hashable

    def to_dict(self) -> dict:
        """The model as lists (inf for "none"; the CLI writes it as null)."""
        return {name: getattr(self, name).tolist() for name in FIELDS}

    def __repr__(self) -> str:
        def show(a):
            return "none" if not np.any(a) or np.isinf(a).all() else a.tolist()

        body = ", ".join(f"{k}={show(getattr(self, k))}" for k in FIELDS)
        return f"ActuatorModel(n={self.n}, {body})"


def actuator_model(
    n: int,
    *,
    no_load_speed: ArrayLike | None = None,
    viscous: ArrayLike | None = None,
    coulomb: ArrayLike | None = None,
    qd_limits: ArrayLike | None = None,
) -> ActuatorModel:
    """A validated :class:`ActuatorModel` of ``n`` joints.

    Each argument is one number (every joint), ``n`` numbers, or None (ideal:
    no motor line, no friction, no speed limit).

    Parameters
    ----------
    n : int
    no_load_speed : float or (n,) array_like, optional
        omega0 in rad/s, positive (``inf`` for no line on that joint).
    viscous : float or (n,) array_like, optional
        B in N m s/rad, non-negative and finite.
    coulomb : float or (n,) array_like, optional
        F in N m, non-negative and finite.
    qd_limits : float or (n,) array_like, optional
        Joint-speed limits in rad/s, positive (``inf`` for none).

    Examples
    --------
    >>> act = actuator_model(3, no_load_speed=4.0)
    >>> lo, hi = act.limits([[2.0, 0.0, -2.0]], [-100, -30, -4], [100, 30, 4])
    >>> hi.tolist(), lo.tolist()
    ([[50.0, 30.0, 4.0]], [[-100.0, -30.0, -2.0]])
    """
    n = int(n)
    values = {
        "no_load_speed": _per_joint(
            "no_load_speed", no_load_speed, n, default=math.inf, infinite=True, positive=True
        ),
        "viscous": _per_joint("viscous", viscous, n, default=0.0, infinite=False, positive=False),
        "coulomb": _per_joint("coulomb", coulomb, n, default=0.0, infinite=False, positive=False),
        "qd_limits": _per_joint(
            "qd_limits", qd_limits, n, default=math.inf, infinite=True, positive=True
        ),
    }
    for arr in values.values():
        arr.flags.writeable = False
    return ActuatorModel(**values)


def ideal_actuators(n: int) -> ActuatorModel:
    """The paper's actuators: no motor line, no friction, no speed limit."""
    return actuator_model(n)
