"""Capability along a ray of joint velocities: :func:`velocity_sweep` (the paper's Figure 2)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._records import summary_repr
from .._validation import check_vector
from ..capability import empirical_beta
from ..robot import require_radius
from ._api import analyze_batch

__all__ = ["VelocitySweep", "velocity_sweep"]


@dataclass(frozen=True)
class VelocitySweep:
    """Capability along a ray of joint velocities qd = w * qd_direction (Figure 2).

    Attributes
    ----------
    q : (n,) ndarray
        The fixed configuration.
    qd_direction : (n,) ndarray
        The velocity direction as given (not normalized).
    omega : (k,) ndarray
        Scale factors w.
    speed : (k,) ndarray
        |qd| = |w| |qd_direction| in rad/s.
    qd : (k, n) ndarray
    radius, margin : (k,) ndarray
        r* and the signed margin, m/s^2.
    x_vel, x_grav : (k, m) ndarray
    beta : float
        Empirical beta of Eq. (19): max |x_vel| / |qd|^2 over the sweep.
    """

    q: NDArray[np.float64]
    qd_direction: NDArray[np.float64]
    omega: NDArray[np.float64]
    speed: NDArray[np.float64]
    qd: NDArray[np.float64]
    radius: NDArray[np.float64]
    margin: NDArray[np.float64]
    x_vel: NDArray[np.float64]
    x_grav: NDArray[np.float64]
    beta: float

    def __repr__(self) -> str:
        speeds = f"{self.speed.min():.4g} .. {self.speed.max():.4g}" if self.speed.size else "none"
        return summary_repr(
            self, q=self.q, qd_direction=self.qd_direction, speeds=speeds, beta=self.beta
        )


def velocity_sweep(robot, q: ArrayLike, qd_direction: ArrayLike, omega: ArrayLike) -> VelocitySweep:
    """Analyse ``robot`` at ``q`` for qd = w * qd_direction, for each w in ``omega``.

    Parameters
    ----------
    robot : RobotModel
    q : (n,) array_like
    qd_direction : (n,) array_like
        Non-zero joint-velocity direction (the paper: [1, 1, 1]).
    omega : (k,) array_like
        Scale factors (the paper: 0 to 4 rad/s).

    Returns
    -------
    VelocitySweep

    Examples
    --------
    >>> from dynmanip.robot import chiacchio3
    >>> s = velocity_sweep(chiacchio3(), [1.5708, -1.5708, -1.5708], [1, 1, 1], [0, 1, 2])
    >>> round(s.beta, 2)
    1.28
    """
    require_radius(robot, "velocity_sweep")
    q = check_vector("q", q, robot.n)
    direction = check_vector("qd_direction", qd_direction, robot.n)
    if not np.any(direction):
        raise ValueError("qd_direction must be a non-zero vector")
    omega = check_vector("omega", omega)
    if omega.size == 0:
        raise ValueError("omega must have at least one entry")
    qd = omega[:, None] * direction
    res = analyze_batch(robot, np.tile(q, (omega.size, 1)), qd, facets=False)
    moving = np.any(qd != 0, axis=1)
    beta = empirical_beta(res.x_vel[moving], qd[moving]) if moving.any() else float("nan")
    return VelocitySweep(
        q=q,
        qd_direction=direction,
        omega=omega,
        speed=np.abs(omega) * np.linalg.norm(direction),
        qd=qd,
        radius=res.radius,
        margin=res.margin,
        x_vel=res.x_vel,
        x_grav=res.x_grav,
        beta=beta,
    )
