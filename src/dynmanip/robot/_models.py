"""The pinocchio models: read from a URDF file or built from the links of a planar chain.

This is the only module of dynmanip that imports :mod:`pinocchio` (lazily, in
:func:`pinocchio`); :mod:`._pinocchio` wraps the models in
:class:`~dynmanip.robot.Robot`, and everything else works on the plain arrays
a Robot returns.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import sys
import tempfile
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from .._validation import check_number
from ._urdf import RobotModelError, UrdfDescription, read_urdf

__all__ = [
    "RobotModelError",
    "build_planar_model",
    "effort_limits",
    "frame_index",
    "joint_names",
    "pinocchio",
    "set_gravity",
    "urdf_model",
]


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


def urdf_model(
    path: str, locked_joints: Sequence[str] = (), *, allow_invalid_inertia: bool = False
):
    """The pinocchio model of a URDF file, with ``locked_joints`` held at their neutral position.

    The file is checked first (:func:`~dynmanip.robot._urdf.read_urdf`):
    ``continuous`` joints become unbounded revolute joints, mimic joints
    follow their leaders (locking a leader locks its followers), and a
    ``floating`` or ``planar`` joint must be locked.

    Raises
    ------
    RobotModelError
        If the file is missing, cannot be parsed (with the parser's own
        message) or fails a check of :func:`read_urdf`; a joint to lock does
        not exist, is fixed, or follows a leader that is not locked; a base
        joint is not locked; a joint moves no mass; or nothing can move.
    """
    urdf = read_urdf(path)
    requested = list(locked_joints)
    try:
        model = _parse(urdf.xml, path, mimic=True)
    except RobotModelError as exc:
        if "mimic" not in str(exc).lower():
            raise
        # pinocchio models a mimic joint only after its leader in the tree; locked, the
        # mimic joints need no modelling, and the rest of the file loads without them
        model = _parse(urdf.xml, path, mimic=False)
        free = [f for f, lead in urdf.mimic.items() if f not in requested and lead not in requested]
        if free:
            raise RobotModelError(
                f"URDF {path}: pinocchio cannot model the mimic joint(s) {_few(free)} (it needs "
                "a mimic joint after its leader in the tree); lock them (locked_joints, --lock) "
                "to analyse the rest"
            ) from None
        requested += [f for f, lead in urdf.mimic.items() if f not in requested]
        urdf = dataclasses.replace(urdf, mimic={})  # independent joints now, and all locked
    locked = _joints_to_lock(model, urdf, requested)
    unlocked_base = {j: kind for j, kind in urdf.base_joints.items() if j not in locked}
    if unlocked_base:
        joint, kind = next(iter(unlocked_base.items()))
        raise RobotModelError(
            f"URDF {path}: joint {joint!r} is {kind}: dynmanip analyses fixed-base arms; "
            f"lock it (locked_joints=[{joint!r}], --lock {joint}) to hold the base at its origin"
        )
    if locked:
        model = _reduced(model, locked)
    if model.nv == 0:
        raise RobotModelError(f"URDF {path} has no movable joints")
    _check_inertias_that_move(model, urdf, path, allow_invalid_inertia)
    _check_every_joint_moves_mass(model, urdf, path)
    return model


def _check_inertias_that_move(
    model, urdf: UrdfDescription, path: str, allow_invalid_inertia: bool
) -> None:
    """Refuse impossible inertials of links that a joint moves (the others change no term)."""
    pin = pinocchio()
    for frame in model.frames:
        problem = urdf.impossible_inertias.get(frame.name)
        if frame.type != pin.FrameType.BODY or frame.parentJoint == 0 or problem is None:
            continue
        if allow_invalid_inertia and not problem.startswith("negative mass"):
            continue
        hint = (
            ""
            if problem.startswith("negative")
            else ("; allow_invalid_inertia=True (--allow-invalid-inertia) loads it anyway")
        )
        raise RobotModelError(
            f"URDF {path}: link {frame.name!r} has a physically impossible inertial: "
            f"{problem}{hint}"
        )


def _parse(xml: str, path: str, *, mimic: bool):
    """pinocchio's model of checked URDF text; its parser's complaints become one line."""
    pin = pinocchio()
    try:
        with _captured_native_stderr() as native:
            return pin.buildModelFromXML(xml, mimic=mimic)
    except Exception as exc:  # pinocchio raises bare RuntimeError/ValueError on bad XML
        detail = " ".join(" ".join(native).split())
        reason = " ".join(str(exc).split())
        extra = f" (parser: {detail})" if detail else ""
        raise RobotModelError(f"cannot parse URDF {path}: {reason}{extra}") from None


def _few(names: list[str], shown: int = 4) -> str:
    """``'a', 'b', 'c'`` or ``'a', 'b', ... (12 in all)``."""
    head = ", ".join(repr(n) for n in names[:shown])
    return head if len(names) <= shown else f"{head}, ... ({len(names)} in all)"


def _joints_to_lock(model, urdf: UrdfDescription, requested: list[str]) -> list[str]:
    """``requested`` plus the mimic joints that follow them, checked against the model."""
    for joint in requested:
        if not isinstance(joint, str) or not model.existJointName(joint):
            fixed = isinstance(joint, str) and joint in _fixed_joints(model)
            why = "is a fixed joint (nothing to lock)" if fixed else "is not a joint of the model"
            raise RobotModelError(f"cannot lock {joint!r}: it {why}")
        leader = urdf.mimic.get(joint)
        if leader is not None and leader not in requested:
            raise RobotModelError(
                f"cannot lock {joint!r} alone: it mimics {leader!r}; lock {leader!r} to hold both"
            )
    locked = list(dict.fromkeys(requested))
    for joint in locked:  # grows while followers of followers are appended
        locked.extend(f for f, lead in urdf.mimic.items() if lead == joint and f not in locked)
    return locked


_CLASH = " (joint)"  # URDF names have no spaces in practice


def _reduced(model, locked: list[str]):
    """``model`` with the joints ``locked`` held at their neutral position.

    pinocchio's reduction looks frames up by the joint's name and fails when
    a link has the same name (Z1's ``gripperStator``, SO-100's ``gripper``);
    such joints and their frames carry a suffix while it runs.
    """
    pin = pinocchio()
    links = {f.name for f in model.frames if f.type == pin.FrameType.BODY}
    for i, frame in enumerate(model.frames):
        if frame.type != pin.FrameType.BODY and frame.name in links:
            frame.name += _CLASH
            model.frames[i] = frame  # the list holds copies
    for j in range(model.njoints):
        if model.names[j] in links:
            model.names[j] += _CLASH
    ids = [model.getJointId(j + _CLASH if j in links else j) for j in locked]
    reduced = pin.buildReducedModel(model, ids, pin.neutral(model))
    for i, frame in enumerate(reduced.frames):
        if frame.name.endswith(_CLASH):
            frame.name = frame.name[: -len(_CLASH)]
            reduced.frames[i] = frame
    for j in range(reduced.njoints):
        if reduced.names[j].endswith(_CLASH):
            reduced.names[j] = reduced.names[j][: -len(_CLASH)]
    return reduced


def _fixed_joints(model) -> set[str]:
    pin = pinocchio()
    return {f.name for f in model.frames if f.type == pin.FrameType.FIXED_JOINT}


def _check_every_joint_moves_mass(model, urdf: UrdfDescription, path: str) -> None:
    """Refuse joints whose whole subtree has neither mass nor inertia (M is then singular)."""
    pin = pinocchio()
    still = []
    for j in range(1, model.njoints):
        if model.nvs[j] == 0:
            continue
        subtree = list(model.subtrees[j])
        for follower, leader in urdf.mimic.items():  # a mimic joint moves with its leader
            if leader == model.names[j] and model.existJointName(follower):
                subtree += list(model.subtrees[model.getJointId(follower)])
        inertias = [model.inertias[k] for k in subtree]
        if all(i.mass == 0 and not np.any(i.inertia) for i in inertias):
            still.append((model.names[j], subtree))
    if not still:
        return
    joint, subtree = still[0]
    links = [
        f.name
        for f in model.frames
        if f.type == pin.FrameType.BODY
        and f.parentJoint in subtree
        and f.name in urdf.links_without_mass
    ]
    joints = ", ".join(repr(str(nm)) for nm, _ in still)
    raise RobotModelError(
        f"URDF {path}: joint(s) {joints} move no mass, so M is singular "
        f"(links without <inertial>: {', '.join(map(repr, links)) or 'none'}); "
        "add inertials or lock the joint(s)"
    )


def frame_index(model, name: str) -> int:
    """Index of the frame ``name``; a link (body) frame wins over a joint frame of the same name.

    URDFs may give a link and a joint the same name (``gripper``); the task
    frame is then the link.

    Raises
    ------
    RobotModelError
        If no frame has that name.
    """
    pin = pinocchio()
    matches = [i for i, f in enumerate(model.frames) if f.name == name]
    if not matches:
        known = ", ".join(dict.fromkeys(f.name for f in model.frames if f.name != "universe"))
        raise RobotModelError(f"unknown frame {name!r}; the model has: {known}")
    bodies = [i for i in matches if model.frames[i].type == pin.FrameType.BODY]
    return (bodies or matches)[0]


def effort_limits(model) -> NDArray[np.float64]:
    """The URDF ``effort`` limits of the joints, N m; raises if a joint has none."""
    effort = np.array(model.effortLimit, dtype=float)
    bad = []
    for j in range(1, model.njoints):  # per joint, not per coordinate: names and nv differ
        e = effort[model.idx_vs[j] : model.idx_vs[j] + model.nvs[j]]
        if e.size and not np.all(np.isfinite(e) & (e > 0)):
            bad.append(str(model.names[j]))
    if bad:
        raise RobotModelError(
            f"URDF gives no positive effort limit for joints {bad}; pass tau_limits"
        )
    return effort


def joint_names(model) -> list[str]:
    """Names of the joints that have a velocity coordinate (not the mimic followers), in order."""
    return [str(model.names[j]) for j in range(1, model.njoints) if model.nvs[j] > 0]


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
