"""The a priori velocity-robust radius against the actual r* along a sequence of states."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import check_fraction, check_states
from ..capability import AccelerationPolytope
from ..robot import actuators_of, require_radius, torque_limits
from ._beta import tight_beta
from ._hessians import scale_hessians, velocity_hessians
from ._robustness import check_qd_scale, robustness_from_polytope

__all__ = ["RobustnessAlongStates", "robustness_along", "stationary_polytopes"]


@dataclass(frozen=True)
class RobustnessAlongStates:
    """The a priori velocity-robust radius against the actual r* along states.

    Attributes
    ----------
    speed : (T,) ndarray
        ``|qd_t|`` (or ``|qd_t / qd_scale|``).
    actual_radius : (T,) ndarray
        r* of the polytope at the state (q_t, qd_t), computed directly from
        Eq. (12) with ``x_bias = x_vel + x_grav`` (a posteriori).
    robust_radius : (T,) ndarray
        r*(q_t, speed_t): the bound for every ``|qd| <= speed_t`` (a priori).
    robust_radius_at_speed : (T,) ndarray
        The bound for every ``|qd| = speed_t``; ``robust <= at_speed <= actual``.
    stationary_radius : (T,) ndarray
        r*(q_t, 0).
    x_vel_norm : (T,) ndarray
        ``|x_vel(q_t, qd_t)|``.
    safe_speed, zero_speed : (T,) ndarray
        At each q_t (inf where velocity never reduces the radius).
    beta : (T,) ndarray or None
        Tight beta(q_t), when asked for.
    fraction : float
    """

    speed: NDArray[np.float64]
    actual_radius: NDArray[np.float64]
    robust_radius: NDArray[np.float64]
    robust_radius_at_speed: NDArray[np.float64]
    stationary_radius: NDArray[np.float64]
    x_vel_norm: NDArray[np.float64]
    safe_speed: NDArray[np.float64]
    zero_speed: NDArray[np.float64]
    beta: NDArray[np.float64] | None
    fraction: float

    @property
    def margin(self) -> NDArray[np.float64]:
        """``actual_radius - robust_radius`` (never negative, up to round-off), shape (T,)."""
        return self.actual_radius - self.robust_radius

    def violations(self, atol: float = 1e-9) -> int:
        """Number of states where the actual r* falls below the a priori bound by > atol.

        Checked against ``robust_radius_at_speed`` (the bound for ``|qd|`` exactly
        the state's speed), the tighter of the two bounds; ``atol`` is relative
        to the largest stationary radius.
        """
        scale = max(1.0, float(np.max(self.stationary_radius, initial=0.0)))
        return int(np.sum(self.actual_radius < self.robust_radius_at_speed - atol * scale))

    def columns(self) -> dict:
        """Columns for :func:`~dynmanip.report.write_csv`."""
        cols = {
            "speed": self.speed,
            "actual_radius": self.actual_radius,
            "robust_radius": self.robust_radius,
            "robust_radius_at_speed": self.robust_radius_at_speed,
            "stationary_radius": self.stationary_radius,
            "x_vel_norm": self.x_vel_norm,
            "safe_speed": self.safe_speed,
            "zero_speed": self.zero_speed,
        }
        if self.beta is not None:
            cols["beta"] = self.beta
        return cols


def robustness_along(
    robot,
    Q: ArrayLike,
    QD: ArrayLike,
    *,
    fraction: float = 0.5,
    qd_scale: ArrayLike | None = None,
    with_beta: bool = False,
) -> RobustnessAlongStates:
    """A priori meets a posteriori: robust radius at the current speed vs the actual r*.

    For each state (q_t, qd_t) computes the actual acceleration radius of the
    polytope at that state (Eq. (12), the library's direct route) and the
    velocity-robust radius r*(q_t, |qd_t|) from H_k(q_t) (this module).  By
    construction the actual value can never fall below the bound; the result
    lets you check it (:meth:`RobustnessAlongStates.violations`) and plot it.
    With a robot's real actuators (:mod:`dynmanip.actuators`) both sides
    include them: the bound is then the certified one of
    :mod:`dynmanip.velocity_map._actuated`.

    Parameters
    ----------
    robot : RobotModel
    Q, QD : (T, n) array_like
        Joint positions and velocities, one state per row.
    fraction : float, default 0.5
        For the safe speed at each q_t.
    qd_scale : (n,) array_like, optional
        Per-joint velocity scale (speed = ``|qd / qd_scale|``).
    with_beta : bool, default False
        Also compute the tight beta(q_t) (slower: one sphere search per state).

    Returns
    -------
    RobustnessAlongStates
    """
    from ..analysis import analyze_batch

    require_radius(robot, "robustness_along")
    Q, QD = check_states(robot.n, Q, QD)
    if Q.shape[0] == 0:
        raise ValueError("Q must contain at least one state")
    scale = check_qd_scale(qd_scale, robot.n)
    fraction = check_fraction("fraction", fraction)
    actual = analyze_batch(robot, Q, QD, facets=False)  # the a posteriori r*, in one pass
    # The a priori side depends on q only: once per run of equal configurations.
    new = np.ones(Q.shape[0], dtype=bool)
    new[1:] = np.any(Q[1:] != Q[:-1], axis=1)
    starts = np.flatnonzero(new)
    run = np.cumsum(new) - 1
    robs, betas = [], []
    act = actuators_of(robot)  # the actual r* has the robot's actuators; so must the bound
    actuated = None if act.ideal else (act, *torque_limits(robot), scale)
    for q, P0 in zip(Q[starts], stationary_polytopes(robot, Q[starts])):
        H = velocity_hessians(robot, q)
        if scale is not None:
            H = scale_hessians(H, scale)
        robs.append(robustness_from_polytope(P0, H, fraction, actuated))
        betas.append(tight_beta(H, rtol=1e-6).beta if with_beta else np.nan)
    speed = np.linalg.norm(QD if scale is None else QD / scale, axis=1)
    per_state = [robs[r] for r in run]
    return RobustnessAlongStates(
        speed=speed,
        actual_radius=actual.radius,
        robust_radius=np.array([rob.radius(v) for rob, v in zip(per_state, speed)]),
        robust_radius_at_speed=np.array(
            [rob.radius_at_speed(v) for rob, v in zip(per_state, speed)]
        ),
        stationary_radius=np.array([rob.stationary_radius for rob in per_state]),
        x_vel_norm=np.linalg.norm(actual.x_vel, axis=1),
        safe_speed=np.array([rob.safe_speed for rob in per_state]),
        zero_speed=np.array([rob.zero_speed for rob in per_state]),
        beta=np.array(betas)[run] if with_beta else None,
        fraction=fraction,
    )


def stationary_polytopes(robot, Q: NDArray[np.float64]) -> list[AccelerationPolytope]:
    """The polytopes at rest (gravity bias only) at the configurations ``Q (K, n)``, batched."""
    from ..analysis import analyze_batch

    P = analyze_batch(robot, Q, facets=False, polytopes=True).polytopes
    return [P.item(i, AccelerationPolytope) for i in range(len(P))]
