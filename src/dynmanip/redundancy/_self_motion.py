"""The self-motion of a redundant arm, with the method chosen for the arm."""

from __future__ import annotations

from numpy.typing import ArrayLike

from .._validation import MAX_POINTS, check_count, check_joint_vector
from ..robot import PlanarChain, is_angular
from ._continuation import SelfMotionCurve, trace_self_motion
from ._null_space import check_index
from ._planar3 import planar3_self_motion

__all__ = ["self_motion"]


_WHY = "the search keeps every sampled polytope"


def self_motion(
    robot,
    q0: ArrayLike,
    *,
    drive: int = 0,
    points: int = 800,
    branch: str = "both",
    step: float = 0.02,
    max_points: int = 5000,
) -> SelfMotionCurve:
    """The configurations that hold the end-effector where ``q0`` puts it, in order.

    A planar three-link chain (:class:`~dynmanip.robot.PlanarChain` with n = 3)
    uses the closed form (:func:`planar3_self_motion`), sampled at ``points``
    joint-1 angles per branch strictly inside the joint-1 interval; any other
    arm with one degree of redundancy is traced by numerical continuation
    (:func:`trace_self_motion`).

    Parameters
    ----------
    robot : RobotModel
    q0 : (n,) array_like
        Start configuration (regular: not a singularity).
    drive : int, default 0
        Joint (0-based) whose increase orients the continuation.
    points : int, default 800
        Closed form: joint-1 samples per branch.
    branch : {"both", "start", "other"}
        Closed form: the whole loop (up the start's elbow branch and back
        along the other, as the continuation traces it), the start's branch
        only (the paper's Figure 4) or the other branch.
    step, max_points
        Continuation: step along the curve in joint space (rad) and the
        largest number of points.

    Returns
    -------
    SelfMotionCurve

    Raises
    ------
    ValueError
        If the arm has no redundancy, more than one degree of it (and no
        closed form), ``q0`` is singular, or an option is out of range.
    """
    q0 = check_joint_vector("q0", q0, robot)
    drive = check_index("drive", drive, robot.n)
    # both sizes, whichever method runs: a script's bad option is not hidden by the arm it used
    points = check_count("points", points, maximum=MAX_POINTS, why=_WHY)
    check_count("max_points", max_points, minimum=2, maximum=MAX_POINTS, why=_WHY)
    if any(is_angular(name) for name in robot.task_axes):
        raise ValueError(
            f"the self-motion search holds the task position fixed; the task "
            f"{','.join(robot.task_axes)} has angular components, which it does not support "
            "(use linear axes x, y, z)"
        )
    if isinstance(robot, PlanarChain) and robot.n == 3 and robot.axes == (0, 1):
        return planar3_self_motion(robot.lengths, q0).sampled(points, branch)
    if robot.n - robot.m != 1:
        raise ValueError(
            f"{robot.name} has {robot.n - robot.m} degrees of redundancy (n = {robot.n}, m = "
            f"{robot.m}); the self-motion search needs exactly one (numerical continuation "
            "traces a curve)"
        )
    return trace_self_motion(robot, q0, step=step, max_points=max_points, drive=drive)
