"""Everything the velocity-bias map says about a robot at one configuration."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import check_fraction, check_joint_vector
from ..capability import AccelerationPolytope
from ..dynamics import gravity_bias
from ..robot import actuators_of, require_radius, torque_limits
from ._along import stationary_polytopes
from ._beta import BETA_RTOL, VelocityMap, velocity_map
from ._bias_set import VelocityBiasSet, velocity_bias_set
from ._hessians import scale_hessians, velocity_hessians
from ._robustness import VelocityRobustness, check_qd_scale, robustness_from_polytope

__all__ = ["VelocityAnalysis", "velocity_analysis"]


@dataclass(frozen=True)
class VelocityAnalysis:
    """Everything the velocity-bias map says about a robot at one configuration.

    Attributes
    ----------
    robot : str
        Robot name.
    q : (n,) ndarray
        Configuration.
    x : (m,) ndarray
        End-effector position, m.
    J : (m, n) ndarray
    M : (n, n) ndarray
    x_grav : (m,) ndarray
        Gravity bias, m/s^2.
    qd_scale : (n,) ndarray or None
        Per-joint velocity scale; when given, every speed is the norm of
        ``qd / qd_scale`` and H is in those units.
    H : (m, n, n) ndarray
        Velocity Hessians (scaled if ``qd_scale``).
    map : VelocityMap
        Tight beta and extreme directions.
    polytope : AccelerationPolytope
        The stationary polytope (gravity bias only).
    robustness : VelocityRobustness
        r*(q, v), safe speed, zero speed, with ideal actuators (the paper's).
    robustness_actuators : VelocityRobustness or None
        The same with the robot's actuators (:mod:`dynmanip.actuators`): motor
        torque-speed lines and friction lower the radius and the speeds.  The
        same object as ``robustness`` when the actuators are ideal.
    """

    robot: str
    q: NDArray[np.float64]
    x: NDArray[np.float64]
    J: NDArray[np.float64]
    M: NDArray[np.float64]
    x_grav: NDArray[np.float64]
    qd_scale: NDArray[np.float64] | None
    H: NDArray[np.float64]
    map: VelocityMap
    polytope: AccelerationPolytope
    robustness: VelocityRobustness
    robustness_actuators: VelocityRobustness | None = None

    def bias_set(self, speed: float = 1.0, *, num: int = 720) -> VelocityBiasSet:
        """The velocity-bias set at ``speed``; see :func:`velocity_bias_set`."""
        return velocity_bias_set(self.H, speed=speed, num=num)

    def _actuated_dict(self, speed: float) -> dict:
        """The ``*_actuators`` keys: the radius and speeds with the robot's actuators."""
        rob = self.robustness if self.robustness_actuators is None else self.robustness_actuators
        return {
            "robust_radius_actuators": rob.radius(speed),
            "robust_radius_at_speed_actuators": rob.radius_at_speed(speed),
            "safe_speed_actuators": rob.safe_speed,
            "zero_speed_actuators": rob.zero_speed,
            "empty_speed": rob.empty_speed,
        }

    def to_dict(self, speed: float = 1.0) -> dict:
        """The JSON form printed by ``dynmanip velocity --json``.

        Keys include ``H`` (m x n x n), ``beta``, ``robust_radius`` (at
        ``speed``), ``stationary_radius``, ``safe_speed`` and ``zero_speed``
        (ideal actuators), the same with the robot's actuators
        (``robust_radius_actuators``, ``safe_speed_actuators``,
        ``zero_speed_actuators``, ``empty_speed``) (inf is written as null by
        the CLI).
        """
        rob, b = self.robustness, self.map.beta
        return {
            "robot": self.robot,
            "q": self.q.tolist(),
            "x": self.x.tolist(),
            "qd_scale": None if self.qd_scale is None else self.qd_scale.tolist(),
            "H": self.H.tolist(),
            "beta": b.beta,
            "beta_upper": b.upper,
            "beta_qd": b.qd.tolist(),
            "beta_direction": b.direction.tolist(),
            "axes": [
                {
                    "direction": d.direction.tolist(),
                    "max": d.max,
                    "qd_max": d.qd_max.tolist(),
                    "min": d.min,
                    "qd_min": d.qd_min.tolist(),
                }
                for d in self.map.axes
            ],
            "x_grav": self.x_grav.tolist(),
            "speed": float(speed),
            "robust_radius": rob.radius(speed),
            "robust_radius_at_speed": rob.radius_at_speed(speed),
            "worst_qd": rob.worst_qd(speed).tolist(),
            "stationary_radius": rob.stationary_radius,
            "fraction": rob.fraction,
            "safe_speed": rob.safe_speed,
            "zero_speed": rob.zero_speed,
            **self._actuated_dict(speed),
            "facets": {
                "normals": rob.normals.tolist(),
                "offsets": rob.offsets.tolist(),
                "eigenvalues": rob.facet_eigenvalues.tolist(),
            },
        }


def velocity_analysis(
    robot,
    q: ArrayLike,
    *,
    fraction: float = 0.5,
    qd_scale: ArrayLike | None = None,
    rtol: float = BETA_RTOL,
) -> VelocityAnalysis:
    """The velocity-bias map, tight beta and velocity-robust radius of ``robot`` at ``q``.

    Parameters
    ----------
    robot : Robot
    q : (n,) array_like
    fraction : float, default 0.5
        For the safe speed, in (0, 1].
    qd_scale : (n,) array_like, optional
        Per-joint velocity limits; speeds are then measured as ``|qd / qd_scale|``.
    rtol : float
        Relative gap of the beta certificate.

    Returns
    -------
    VelocityAnalysis

    Examples
    --------
    >>> from dynmanip.robot import chiacchio3
    >>> va = velocity_analysis(chiacchio3(), [np.pi / 2, -np.pi / 2, -np.pi / 2])
    >>> round(va.map.beta.beta, 3), round(va.robustness.safe_speed, 2)
    (1.308, 5.14)
    """
    require_radius(robot, "velocity_analysis")
    q = check_joint_vector("q", q, robot)
    scale = check_qd_scale(qd_scale, robot.n)
    fraction = check_fraction("fraction", fraction)
    H = velocity_hessians(robot, q)
    if scale is not None:
        H = scale_hessians(H, scale)
    terms = robot.batch_terms(q[None])[0]  # at rest
    (P0,) = stationary_polytopes(robot, q[None])
    rob = robustness_from_polytope(P0, H, fraction)
    act = actuators_of(robot)
    rob_act = rob
    if not act.ideal:
        rob_act = robustness_from_polytope(P0, H, fraction, (act, *torque_limits(robot), scale))
    return VelocityAnalysis(
        robot=robot.name,
        q=q,
        x=terms.x,
        J=terms.J,
        M=terms.M,
        x_grav=gravity_bias(terms.J, terms.M, terms.G),
        qd_scale=scale,
        H=H,
        map=velocity_map(H, rtol=rtol),
        polytope=P0,
        robustness=rob,
        robustness_actuators=rob_act,
    )
