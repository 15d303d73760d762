"""Robots by name: the paper's arm and the standard arms of ``example-robot-data``."""

from __future__ import annotations

import functools
import os
from collections.abc import Sequence
from dataclasses import dataclass

from numpy.typing import ArrayLike

from ._pinocchio import STANDARD_GRAVITY, Robot, RobotModelError
from ._planar import chiacchio3

__all__ = ["load_robot", "robot_names", "describe_robots", "example_robot_data_dir"]


@dataclass(frozen=True)
class _ExampleArm:
    """A fixed-base arm shipped by the ``example-robot-data`` package."""

    urdf: str  # path below example-robot-data's robots/ folder
    frame: str  # default end-effector frame
    locked: tuple[str, ...] = ()  # joints that are not part of the arm (gripper fingers)


_EXAMPLE_ARMS = {
    "panda": _ExampleArm(
        "panda_description/urdf/panda.urdf",
        "panda_hand_tcp",
        ("panda_finger_joint1", "panda_finger_joint2"),
    ),
    "ur5": _ExampleArm("ur_description/urdf/ur5_robot.urdf", "tool0"),
    "ur10": _ExampleArm("ur_description/urdf/ur10_robot.urdf", "tool0"),
    "xarm7": _ExampleArm("xarm_description/urdf/xarm7.urdf", "link_eef"),
}

_NAMED_ROBOTS = {
    "chiacchio3": "the paper's planar three-link arm (Section III)",
    "panda": "Franka Emika Panda, 7 arm joints (fingers locked), frame panda_hand_tcp [robots]",
    "ur5": "Universal Robots UR5, 6 joints, frame tool0 [robots]",
    "ur10": "Universal Robots UR10, 6 joints, frame tool0 [robots]",
    "xarm7": "UFACTORY xArm7, 7 joints, frame link_eef [robots]",
}

_ROBOTS_EXTRA_HINT = "install the optional extra: pip install 'dynmanip[robots]'"


@functools.lru_cache(maxsize=1)
def example_robot_data_dir() -> str:
    """The ``robots`` folder of the installed ``example-robot-data`` package.

    Found without network access: from the package's Python module where it
    ships one (``example_robot_data.path``, releases up to 4.x), otherwise
    from the files the installed distribution lists (``cmeel.prefix/share/
    example-robot-data/robots`` in the cmeel wheels).

    Raises
    ------
    RobotModelError
        If the package is not installed.
    """
    try:
        from example_robot_data.path import EXAMPLE_ROBOT_DATA_MODEL_DIR  # type: ignore

        if os.path.isdir(EXAMPLE_ROBOT_DATA_MODEL_DIR):
            return str(EXAMPLE_ROBOT_DATA_MODEL_DIR)
    except ImportError:
        pass
    from importlib import metadata

    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        raise RobotModelError(
            f"the named arms need the example-robot-data package; {_ROBOTS_EXTRA_HINT}"
        ) from None
    marker = "share/example-robot-data/robots/"
    for file in dist.files or ():
        text = str(file).replace("\\", "/")
        if marker in text:
            root = text[: text.index(marker) + len(marker)]
            path = str(dist.locate_file(root))
            if os.path.isdir(path):
                return path
    raise RobotModelError(
        "example-robot-data is installed but ships no robots/ folder; "
        f"reinstall it ({_ROBOTS_EXTRA_HINT})"
    )


def _example_arm(
    name: str, gravity: float, payload: float, axes, task_scale, actuators: dict
) -> Robot:
    spec = _EXAMPLE_ARMS[name]
    if payload:
        raise RobotModelError(
            f"payload applies to the planar arms; {name} takes its inertias from its URDF"
        )
    path = os.path.join(example_robot_data_dir(), spec.urdf)
    return Robot.from_urdf(
        path,
        spec.frame,
        gravity=gravity,
        locked_joints=spec.locked,
        name=name,
        axes=axes,
        task_scale=task_scale,
        **actuators,
    )


def robot_names() -> list[str]:
    """Names accepted by :func:`load_robot`."""
    return sorted(_NAMED_ROBOTS)


def describe_robots() -> dict[str, str]:
    """Named robots with a one-line description each."""
    return dict(sorted(_NAMED_ROBOTS.items()))


def load_robot(
    name: str,
    *,
    gravity: float = STANDARD_GRAVITY,
    payload: float = 0.0,
    axes: str | Sequence[int | str] | None = None,
    task_scale: ArrayLike | None = None,
    no_load_speed: ArrayLike | None = None,
    viscous: ArrayLike | None = None,
    coulomb: ArrayLike | None = None,
    qd_limits: ArrayLike | None = None,
) -> Robot:
    """A robot by name (see :func:`robot_names`).

    ``"chiacchio3"`` is built in.  The standard arms (``"panda"``, ``"ur5"``,
    ``"ur10"``, ``"xarm7"``) come from the URDFs of the ``example-robot-data``
    package (``pip install 'dynmanip[robots]'``), with the URDF's effort
    limits as torque limits, gravity along -z and only the arm's joints (the
    Panda's fingers are locked at their neutral position).

    Parameters
    ----------
    name : str
        E.g. ``"chiacchio3"`` or ``"panda"``.
    gravity : float, default 9.81
        Gravitational acceleration in m/s^2.
    payload : float, default 0
        Point payload at the tip in kg (planar arms only).
    axes : str or sequence, optional
        Task components (:func:`~dynmanip.robot.parse_axes`), e.g.
        ``"x,y,z,rx,ry,rz"``; by default the frame position (``"xy"`` for the
        planar arms, ``"xyz"`` for the others).
    task_scale : (m,) array_like, optional
        Weights for r* (:attr:`Robot.task_scale`), needed on a mixed task.
    no_load_speed, viscous, coulomb, qd_limits : float or (n,) array_like, optional
        The actuator model (:meth:`Robot.with_actuators`); the standard arms'
        ``qd_limits`` default to their URDF velocity limits.

    Returns
    -------
    Robot

    Raises
    ------
    RobotModelError
        For an unknown name, or a standard arm without example-robot-data.
    """
    given = {"no_load_speed": no_load_speed, "viscous": viscous, "coulomb": coulomb}
    given["qd_limits"] = qd_limits
    actuators = {k: v for k, v in given.items() if v is not None}
    if name == "chiacchio3":
        axes = axes or "xy"
        robot = chiacchio3(gravity=gravity, payload=payload, axes=axes, task_scale=task_scale)
        return robot.with_actuators(**actuators) if actuators else robot
    if name in _EXAMPLE_ARMS:  # the actuators go to from_urdf: the URDF is read once
        return _example_arm(name, gravity, payload, axes or "xyz", task_scale, actuators)
    known = ", ".join(robot_names())
    raise RobotModelError(f"unknown robot {name!r}; known robots: {known} (or use --urdf)")
