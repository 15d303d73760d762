"""Redundancy: self-motion with the end-effector held still, and posture search along it.

Case study B of the paper reconfigures a redundant arm while its end-effector
stays put, looking for the posture with the largest acceleration capability
in a given direction.  For any arm with ``n > m``:

* :func:`self_motion_velocity` -- the joint velocity with ``J qd = 0`` and a
  chosen joint at a chosen speed (the paper: joint 1 at 1 rad/s, "the
  remaining joints move in accordance with the inverse kinematics solution
  given q1");
* :func:`self_motion` -- the self-motion through a configuration, with the
  method chosen for the arm: the closed form of a planar three-link chain
  (:func:`planar3_self_motion`, :func:`planar3_ik`) or numerical continuation
  (:func:`trace_self_motion`) for any arm with one degree of redundancy;
* :func:`posture_search` / :func:`refine_posture` -- along a self-motion, the
  configuration with the largest acceleration along a direction, stationary
  and moving.

Along a self-motion parametrized by the driving joint, the velocity
``qd = speed * n / n[drive]`` (``n`` the null vector of ``J``) diverges where
the curve turns back in that joint (``n[drive] = 0``); for the planar
three-link arm driven by joint 1 these are the ends of the ``q1`` interval,
where links 2 and 3 are straight or folded and the two elbow branches meet.
"""

from .._linalg import RANK_RTOL
from ._continuation import SelfMotionCurve, project_to_position, trace_self_motion
from ._null_space import DRIVE_TOL, self_motion_velocity
from ._planar3 import BRANCHES, Planar3SelfMotion, planar3_ik, planar3_self_motion
from ._posture import (
    PostureOptimum,
    PostureSearch,
    exit_saturation,
    posture_search,
    refine_posture,
)
from ._self_motion import self_motion

__all__ = [
    "BRANCHES",
    "DRIVE_TOL",
    "Planar3SelfMotion",
    "PostureOptimum",
    "PostureSearch",
    "RANK_RTOL",
    "SelfMotionCurve",
    "exit_saturation",
    "planar3_ik",
    "planar3_self_motion",
    "posture_search",
    "project_to_position",
    "refine_posture",
    "self_motion",
    "self_motion_velocity",
    "trace_self_motion",
]
