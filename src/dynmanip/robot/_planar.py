"""Planar chains of uniform rods (the paper's arm) and their closed-form kinematics.

Joint angles are *relative*: link ``i`` points along the absolute angle
``q[0] + ... + q[i]`` measured from the +x axis, the arm moves in the x-y
plane and gravity acts along -y.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import check_number, check_torque_limits, check_vector
from ._actuation import as_build, resolve_actuators
from ._models import build_planar_model
from ._pinocchio import STANDARD_GRAVITY, Robot
from ._task import check_task_scale, parse_axes

__all__ = [
    "PlanarChain",
    "planar_chain",
    "chiacchio3",
    "planar_fk",
    "planar_jacobian",
    "wrap_angle",
    "CHIACCHIO3_LENGTHS",
    "CHIACCHIO3_MASSES",
    "CHIACCHIO3_TAU_LIMITS",
]

CHIACCHIO3_LENGTHS = (1.0, 0.8, 0.5)
CHIACCHIO3_MASSES = (4.0, 2.0, 0.6)
CHIACCHIO3_TAU_LIMITS = (100.0, 30.0, 4.0)
"""The paper's Section III table and L = diag(100, 30, 4) N m."""


class PlanarChain(Robot):
    """A planar serial chain of uniform rods with revolute joints (a :class:`Robot`).

    Build with :func:`planar_chain` or :func:`chiacchio3`.  Task space: the
    planar position (x, y) of the frame ``"tip"``, ``m = 2``, unless other
    ``axes`` were asked for (e.g. ``"x,y,rz"`` adds the angular acceleration
    of the tip in the plane).

    Attributes
    ----------
    lengths, masses : (n,) ndarray
        Link lengths in m and masses in kg.
    payload : float
        Point mass at the tip in kg.
    """

    def __init__(
        self,
        model,
        *,
        lengths: NDArray[np.float64],
        masses: NDArray[np.float64],
        payload: float,
        axes: tuple[int, ...] = (0, 1),
        **kwargs,
    ) -> None:
        super().__init__(model, "tip", axes=axes, **kwargs)
        self.lengths = np.array(lengths, dtype=float)
        self.masses = np.array(masses, dtype=float)
        self.payload = float(payload)

    @classmethod
    def _rebuild(cls, build: dict[str, Any]) -> PlanarChain:
        return planar_chain(**build)

    def with_payload(self, payload: float) -> PlanarChain:
        """The same chain carrying another point payload at the tip (kg)."""
        return self._rebuilt(payload=payload)

    def forward_kinematics(self, q: ArrayLike) -> NDArray[np.float64]:
        """Tip position in closed form, shape (2,) (or (..., 2) for a stack of q)."""
        return planar_fk(self.lengths, np.asarray(q, dtype=float))


def wrap_angle(angle: ArrayLike, center: float = 0.0) -> NDArray[np.float64]:
    """Angles wrapped into ``[center - pi, center + pi)``."""
    return (np.asarray(angle, dtype=float) - center + np.pi) % (2.0 * np.pi) - np.pi + center


def planar_fk(lengths: NDArray[np.float64], q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Tip position of a planar chain, ``(..., n) -> (..., 2)``, in closed form."""
    phi = np.cumsum(q, axis=-1)
    return np.stack(
        [np.sum(lengths * np.cos(phi), axis=-1), np.sum(lengths * np.sin(phi), axis=-1)], axis=-1
    )


def planar_jacobian(lengths: NDArray[np.float64], q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Tip Jacobian of a planar chain at one configuration, shape (2, n), in closed form."""
    phi = np.cumsum(q)
    dx, dy = lengths * np.cos(phi), lengths * np.sin(phi)
    # Column i: z x (x_tip - p_i), the sums over the links from i outward.
    return np.vstack([-np.cumsum(dy[::-1])[::-1], np.cumsum(dx[::-1])[::-1]])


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
    axes: str | Sequence[int | str] = "xy",
    task_scale: ArrayLike | None = None,
    no_load_speed: ArrayLike | None = None,
    viscous: ArrayLike | None = None,
    coulomb: ArrayLike | None = None,
    qd_limits: ArrayLike | None = None,
) -> PlanarChain:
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
    axes : str or sequence, default "xy"
        Task components (:func:`~dynmanip.robot.parse_axes`); in the plane of
        the arm ``x``, ``y`` and ``rz`` move, the others are identically zero.
    task_scale : (m,) array_like, optional
        Weights for r* (:attr:`Robot.task_scale`).
    no_load_speed, viscous, coulomb, qd_limits : float or (n,) array_like, optional
        The actuator model (:func:`~dynmanip.actuators.actuator_model`); ideal by default.

    Returns
    -------
    PlanarChain

    Examples
    --------
    >>> arm = planar_chain([1.0, 0.5], [2.0, 1.0], tau_limits=[50, 10])
    >>> arm.n, arm.m
    (2, 2)
    """
    lengths = check_vector("lengths", lengths)
    masses = check_vector("masses", masses, lengths.size)
    if lengths.size == 0:
        raise ValueError("lengths must have at least one entry")
    if np.any(lengths <= 0):
        raise ValueError(f"lengths must be positive, got {lengths.tolist()}")
    if np.any(masses <= 0):
        raise ValueError(f"masses must be positive, got {masses.tolist()}")
    payload = check_number("payload", payload, minimum=0, unit="kg")
    n = lengths.size
    lo, hi = check_torque_limits(n, tau_limits, tau_min=tau_min, tau_max=tau_max)
    axes_idx = parse_axes(axes)
    scale = check_task_scale(task_scale, len(axes_idx))
    act = resolve_actuators(
        n, lo, hi, no_load_speed=no_load_speed, viscous=viscous, coulomb=coulomb,
        qd_limits=qd_limits,
    )  # fmt: skip
    label = name or f"planar{n}"
    model = build_planar_model(lengths, masses, payload, hi, gravity, label)
    build = {
        "lengths": tuple(lengths),
        "masses": tuple(masses),
        "payload": payload,
        "tau_min": tuple(lo),
        "tau_max": tuple(hi),
        "gravity": float(gravity),
        "name": name,
        "axes": axes_idx,
        "task_scale": None if scale is None else tuple(scale),
        **as_build(act),
    }
    return PlanarChain(
        model,
        lengths=lengths,
        masses=masses,
        payload=payload,
        name=label,
        tau_min=lo,
        tau_max=hi,
        build=build,
        axes=axes_idx,
        task_scale=scale,
        actuators=act,
    )


def chiacchio3(
    *,
    gravity: float = STANDARD_GRAVITY,
    payload: float = 0.0,
    axes: str | Sequence[int | str] = "xy",
    task_scale: ArrayLike | None = None,
) -> PlanarChain:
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
    axes, task_scale
        As for :func:`planar_chain`.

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
        axes=axes,
        task_scale=task_scale,
    )
