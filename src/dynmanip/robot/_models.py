"""The pinocchio models: read from a URDF file or built from the links of a planar chain.

This is the only module of dynmanip that imports :mod:`pinocchio` (lazily, in
:func:`pinocchio`); :mod:`._pinocchio` wraps the models in
:class:`~dynmanip.robot.Robot`, and everything else works on the plain arrays
a Robot returns.
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from .._validation import check_number

__all__ = [
    "RobotModelError",
    "build_planar_model",
    "effort_limits",
    "pinocchio",
    "set_gravity",
    "urdf_model",
]


class RobotModelError(ValueError):
    """A robot description that cannot be used (unreadable URDF, unknown frame, ...)."""


def pinocchio():
    """The :mod:`pinocchio` module, imported on first use (importing dynmanip must not pay)."""
    import pinocchio as pin

    return pin


@contextlib.contextmanager
def _captured_native_stderr():
    """Capture what C++ code writes to file descriptor 2 (urdfdom prints parse errors there).

    Yields a list that receives the captured text, so callers can fold it
    into one error message instead of letting it spill onto the terminal.
    """
    captured: list[str] = []
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield captured
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            captured.append(tmp.read().decode(errors="replace"))


def urdf_model(path: str, locked_joints: Sequence[str] = ()):
    """The pinocchio model of a URDF file, with ``locked_joints`` held at their neutral position.

    Raises
    ------
    RobotModelError
        If the file is missing or cannot be parsed (with the parser's own
        message), a joint to lock does not exist, or nothing can move.
    """
    pin = pinocchio()
    if not os.path.isfile(path):
        raise RobotModelError(f"URDF file not found: {path}")
    try:
        with _captured_native_stderr() as native:
            model = pin.buildModelFromUrdf(path)
    except Exception as exc:  # pinocchio raises bare RuntimeError/ValueError on bad XML
        detail = " ".join(" ".join(native).split())
        reason = " ".join(str(exc).split())
        extra = f" (parser: {detail})" if detail else ""
        raise RobotModelError(f"cannot parse URDF {path}: {reason}{extra}") from exc
    if locked_joints:
        missing = [j for j in locked_joints if not model.existJointName(j)]
        if missing:
            raise RobotModelError(f"unknown joints to lock: {missing}")
        ids = [model.getJointId(j) for j in locked_joints]
        model = pin.buildReducedModel(model, ids, pin.neutral(model))
    if model.nv == 0:
        raise RobotModelError(f"URDF {path} has no movable joints")
    return model


def effort_limits(model) -> NDArray[np.float64]:
    """The URDF ``effort`` limits of the joints, N m; raises if a joint has none."""
    effort = np.array(model.effortLimit, dtype=float)
    bad = [nm for nm, e in zip(list(model.names)[1:], effort) if not (np.isfinite(e) and e > 0)]
    if bad:
        raise RobotModelError(
            f"URDF gives no positive effort limit for joints {bad}; pass tau_limits"
        )
    return effort


def set_gravity(model, gravity: float, axis: int) -> float:
    """Set the model's gravity to ``gravity`` m/s^2 along world ``-axis``; returns it as a float."""
    g = check_number("gravity", gravity, minimum=0, unit="m/s^2")
    vec = np.zeros(3)
    vec[axis] = -g
    model.gravity.linear = vec
    return g


def build_planar_model(
    lengths: NDArray[np.float64],
    masses: NDArray[np.float64],
    payload: float,
    tau_max: NDArray[np.float64],
    gravity: float,
    name: str,
):
    """The pinocchio model of a planar chain of uniform rods (:func:`~dynmanip.robot.planar_chain`).

    Link ``i`` is a rod along its x axis with its centre of mass at its
    midpoint and moment of inertia ``m l^2 / 12`` about it; all joint axes
    are along +z, gravity acts along -y, and the frame ``"tip"`` sits at the
    end of the last link, where the point ``payload`` (kg) is attached.
    """
    pin = pinocchio()
    model = pin.Model()
    model.name = name
    parent = 0
    placement = pin.SE3.Identity()
    n = lengths.size
    for i, (length, mass) in enumerate(zip(lengths, masses)):
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i + 1}")
        rod_inertia = np.diag([0.0, mass * length**2 / 12.0, mass * length**2 / 12.0])
        inertia = pin.Inertia(mass, np.array([length / 2.0, 0.0, 0.0]), rod_inertia)
        if i == n - 1 and payload > 0:
            inertia = inertia + pin.Inertia(payload, np.array([length, 0.0, 0.0]), np.zeros((3, 3)))
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
        model.addJointFrame(jid)
        model.effortLimit[i] = tau_max[i]
        parent = jid
        placement = pin.SE3(np.eye(3), np.array([length, 0.0, 0.0]))
    model.addFrame(pin.Frame("tip", parent, 0, placement, pin.FrameType.OP_FRAME))
    set_gravity(model, gravity, axis=1)
    return model
