"""Robot models: the contract every analysis uses, and the models dynmanip ships.

* :class:`RobotModel` -- the protocol (what an analysis needs from a robot);
* :class:`Robot` -- the pinocchio adapter (with :mod:`._models`, the only
  code that calls pinocchio): any fixed-base URDF arm through
  :meth:`Robot.from_urdf`;
* :class:`PlanarChain`, :func:`planar_chain`, :func:`chiacchio3` -- planar
  chains of uniform rods, the paper's arm among them, with their closed-form
  kinematics (:func:`planar_fk`, :func:`planar_jacobian`);
* :func:`load_robot` -- robots by name (:func:`robot_names`).

Planar chains use relative joint angles in the x-y plane with gravity along
-y; URDF arms use the world frame with gravity along -z.
"""

from ._actuation import actuators_of
from ._catalog import describe_robots, example_robot_data_dir, load_robot, robot_names
from ._models import RobotModelError
from ._pinocchio import STANDARD_GRAVITY, Robot
from ._planar import (
    CHIACCHIO3_LENGTHS,
    CHIACCHIO3_MASSES,
    CHIACCHIO3_TAU_LIMITS,
    PlanarChain,
    chiacchio3,
    planar_chain,
    planar_fk,
    planar_jacobian,
    wrap_angle,
)
from ._protocol import (
    RadiusUnits,
    RobotModel,
    SimulatedRobot,
    radius_units,
    require_radius,
    torque_limits,
)
from ._task import AXIS_NAMES, check_task_scale, is_angular, parse_axes

__all__ = [
    "AXIS_NAMES",
    "CHIACCHIO3_LENGTHS",
    "CHIACCHIO3_MASSES",
    "CHIACCHIO3_TAU_LIMITS",
    "STANDARD_GRAVITY",
    "actuators_of",
    "PlanarChain",
    "RadiusUnits",
    "Robot",
    "RobotModel",
    "RobotModelError",
    "SimulatedRobot",
    "check_task_scale",
    "chiacchio3",
    "describe_robots",
    "example_robot_data_dir",
    "is_angular",
    "load_robot",
    "parse_axes",
    "planar_chain",
    "planar_fk",
    "planar_jacobian",
    "radius_units",
    "require_radius",
    "robot_names",
    "torque_limits",
    "wrap_angle",
]
