"""MuJoCo as an independent physics oracle for the named arms.

Nothing in this module imports :mod:`dynmanip` or pinocchio: it reads the
arms' descriptions itself (the URDF files of example-robot-data, the paper's
rod lengths and masses) and lets MuJoCo, a second rigid-body engine with its
own URDF parser, its own inertia handling and its own recursive algorithms,
compute every term dynmanip takes from pinocchio.

Contents
--------
UrdfArm, PlanarArm
    How a named arm is described: a URDF below example-robot-data's
    ``robots/`` folder with its task frame and locked joints, or a planar
    chain of uniform rods.
ORACLE_ARMS
    The named arms of the catalog, described independently of it.
MujocoArm
    A compiled MuJoCo model of one arm and its terms at a state
    (:meth:`MujocoArm.terms`).
build
    The MuJoCo model of an arm, optionally mutated (a link mass scaled, the
    task frame moved) so that a test can show that the comparison fails.
relative_error
    The norm-relative error with a tiny absolute floor used for every term.

Conventions (those of dynmanip, stated here once more, independently)
--------------------------------------------------------------------
* URDF arms: world frame, gravity along -z, task vector = the world position
  of the task frame's origin; locked joints are held at 0 (pinocchio's
  neutral position for revolute and prismatic joints).
* Planar chains: joints about +z, gravity along -y, task vector = (x, y) of
  the tip.
* ``C`` is the Coriolis and centrifugal torque (MuJoCo's ``qfrc_bias`` with
  gravity switched off), ``G`` the gravity torque (``qfrc_bias`` at qd = 0),
  ``jdot_qdot`` the classical acceleration of the task point at q_dd = 0
  (``mj_jacDot`` times qd), and the biases are taken from MuJoCo's *forward
  dynamics* at zero torque rather than from the formulas of Eqs. (6)-(7):
  ``x_grav = J q_dd`` at (q, 0) and ``x_vel = J q_dd + jdot_qdot`` at (q, qd)
  without gravity.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

__all__ = [
    "GRAVITY",
    "ORACLE_ARMS",
    "MujocoArm",
    "PlanarArm",
    "UrdfArm",
    "build",
    "relative_error",
]

GRAVITY = 9.81
"""Gravitational acceleration of the named arms, m/s^2 (the catalog's default)."""

ABS_FLOOR = 1e-12
"""Absolute floor of :func:`relative_error`, so that a zero reference does not divide by 0."""


@dataclass(frozen=True)
class UrdfArm:
    """A fixed-base arm read from a URDF file of example-robot-data.

    Attributes
    ----------
    urdf : str
        Path below example-robot-data's ``robots/`` folder.
    frame : str
        Task frame: a link name (or a joint name, meaning its child link).
    locked : tuple of str
        Joints held at 0 (made fixed), e.g. a gripper's fingers.
    axes : tuple of int
        World axes of the task vector.
    gravity : (3,) tuple
        Gravity vector, m/s^2.
    """

    urdf: str
    frame: str
    locked: tuple[str, ...] = ()
    axes: tuple[int, ...] = (0, 1, 2)
    gravity: tuple[float, float, float] = (0.0, 0.0, -GRAVITY)


@dataclass(frozen=True)
class PlanarArm:
    """A planar chain of uniform rods: link i along its x axis, joint axes +z, gravity -y.

    Attributes
    ----------
    lengths, masses : tuple of float
        Rod lengths in m and masses in kg.
    frame : str
        dynmanip's name of the task frame (the tip of the last rod).
    axes : tuple of int
        World axes of the task vector.
    gravity : (3,) tuple
        Gravity vector, m/s^2.
    """

    lengths: tuple[float, ...]
    masses: tuple[float, ...]
    frame: str = "tip"
    axes: tuple[int, ...] = (0, 1)
    gravity: tuple[float, float, float] = (0.0, -GRAVITY, 0.0)


ORACLE_ARMS: dict[str, UrdfArm | PlanarArm] = {
    # the paper's arm (Chiacchio), Section III: rods of 1.0/0.8/0.5 m and 4.0/2.0/0.6 kg
    "chiacchio3": PlanarArm((1.0, 0.8, 0.5), (4.0, 2.0, 0.6)),
    "panda": UrdfArm(
        "panda_description/urdf/panda.urdf",
        "panda_hand_tcp",
        ("panda_finger_joint1", "panda_finger_joint2"),
    ),
    "ur5": UrdfArm("ur_description/urdf/ur5_robot.urdf", "tool0"),
    "ur10": UrdfArm("ur_description/urdf/ur10_robot.urdf", "tool0"),
    "xarm7": UrdfArm("xarm_description/urdf/xarm7.urdf", "link_eef"),
}


def relative_error(value: NDArray[np.float64], reference: NDArray[np.float64]) -> float:
    """``||value - reference|| / max(||reference||, ABS_FLOOR)`` (Frobenius norm for matrices)."""
    value, reference = np.asarray(value, dtype=float), np.asarray(reference, dtype=float)
    return float(np.linalg.norm(value - reference) / max(np.linalg.norm(reference), ABS_FLOOR))


# ----------------------------------------------------------------------------- descriptions
_COMPILER = {
    # keep the URDF's <inertial> elements exactly: no inertia from geometry (there is none
    # left anyway), no "balancing" of inertias that violate the triangle inequality, and
    # one MuJoCo body per URDF link so that the task frame stays addressable by name
    "inertiafromgeom": "false",
    "balanceinertia": "false",
    "fusestatic": "false",
    "discardvisual": "true",
    "angle": "radian",
}


def urdf_for_mujoco(
    text: str, locked: tuple[str, ...] = (), mass_scale: dict[str, float] | None = None
) -> tuple[str, ET.Element]:
    """A URDF that MuJoCo loads with the arm's inertials and nothing else.

    Visual and collision geometry (meshes MuJoCo could not find) and joint
    ``<dynamics>`` (damping, friction) are removed, the joints in ``locked``
    become fixed joints (their mimic tags dropped), the masses of the links in
    ``mass_scale`` are multiplied by the given factors, and a ``<mujoco>``
    element sets the compiler options of :data:`_COMPILER`.

    Returns
    -------
    text : str
        The edited URDF.
    root : xml.etree.ElementTree.Element
        Its root element (to look up links and joints).
    """
    root = ET.fromstring(text)
    # direct children only: <transmission> and <gazebo> elements hold <joint> tags of their own
    links = {link.get("name"): link for link in root.findall("link")}
    for link in links.values():
        for tag in ("visual", "collision"):
            for element in link.findall(tag):
                link.remove(element)
    joints = {joint.get("name"): joint for joint in root.findall("joint")}
    missing = [name for name in locked if name not in joints]
    if missing:
        raise KeyError(f"joints to lock not in the URDF: {missing}")
    for name, joint in joints.items():
        for element in joint.findall("dynamics"):
            joint.remove(element)
        if name in locked:
            joint.set("type", "fixed")
            for element in joint.findall("mimic"):
                joint.remove(element)
    for name, factor in (mass_scale or {}).items():
        mass = links[name].find("inertial/mass")
        mass.set("value", repr(float(mass.get("value")) * factor))
    extension = ET.SubElement(root, "mujoco")
    ET.SubElement(extension, "compiler", _COMPILER)
    return ET.tostring(root, encoding="unicode"), root


def planar_mjcf(
    arm: PlanarArm, mass_scale: dict[str, float] | None = None, frame_offset=(0.0, 0.0, 0.0)
) -> str:
    """MJCF of a planar chain of uniform rods; bodies ``link1..``, joints ``joint1..``.

    Rod ``i`` has its centre of mass at its midpoint and moment of inertia
    ``m l^2 / 12`` about its y and z axes; the site ``"task"`` sits at the end
    of the last rod (plus ``frame_offset``).  MuJoCo refuses a zero moment
    about the rod's own axis (dynmanip's rods have one), so it gets that of a
    1 mm rod, ``m (1 mm)^2 / 2``: with every joint axis along +z the angular
    velocity never has an x component, and that moment cannot enter M, C or G.
    """
    scale = mass_scale or {}
    site = np.array([arm.lengths[-1], 0.0, 0.0]) + np.asarray(frame_offset, dtype=float)
    body = ""
    for i in reversed(range(len(arm.lengths))):
        length, name = arm.lengths[i], f"link{i + 1}"
        mass = arm.masses[i] * scale.get(name, 1.0)
        rod = mass * length**2 / 12.0
        tip = "" if body else '<site name="task" pos="{!r} {!r} {!r}"/>'.format(*site.tolist())
        pos = repr(arm.lengths[i - 1]) if i else "0"
        body = (
            f'<body name="{name}" pos="{pos} 0 0">'
            f'<joint name="joint{i + 1}" type="hinge" axis="0 0 1"/>'
            f'<inertial pos="{length / 2.0!r} 0 0" mass="{mass!r}" '
            f'diaginertia="{mass * 0.5e-6!r} {rod!r} {rod!r}"/>{tip}{body}</body>'
        )
    compiler = " ".join(f'{k}="{v}"' for k, v in _COMPILER.items())
    return f"<mujoco><compiler {compiler}/><worldbody>{body}</worldbody></mujoco>"


def _task_body(root: ET.Element, frame: str) -> str:
    """The URDF link whose origin is the task frame (a link, or a joint's child link)."""
    if any(link.get("name") == frame for link in root.findall("link")):
        return frame
    for joint in root.findall("joint"):
        if joint.get("name") == frame:
            return joint.find("child").get("link")
    raise KeyError(f"no link or joint named {frame!r} in the URDF")


# ----------------------------------------------------------------------------- the model
class MujocoArm:
    """A compiled MuJoCo model of an arm, with its active joints in a given order.

    Parameters
    ----------
    model : mujoco.MjModel
        With a site named ``"task"`` at the task frame.
    joints : sequence of str
        Active joint names, in the order the terms are returned.
    axes : tuple of int
        Task components as in dynmanip's ``AXIS_NAMES``: 0-2 the site's
        linear, 3-5 its angular motion (orientation as a rotation vector).
    """

    def __init__(self, model: mujoco.MjModel, joints, axes: tuple[int, ...]) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        ids = [model.joint(name).id for name in joints]
        self.dof = np.array([model.jnt_dofadr[i] for i in ids])
        self.qpos = np.array([model.jnt_qposadr[i] for i in ids])
        if model.nv != len(joints) or model.nq != len(joints):
            raise ValueError(f"MuJoCo has nq={model.nq}, nv={model.nv} for {len(joints)} joints")
        self.site = model.site("task").id
        self.axes = list(axes)

    def _evaluate(self, q: NDArray[np.float64], qd: NDArray[np.float64], gravity: bool) -> dict:
        m, d, dof = self.model, self.data, self.dof
        if gravity:
            m.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_GRAVITY)
        else:
            m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_GRAVITY)
        d.qpos[self.qpos] = q
        d.qvel[dof] = qd
        d.qfrc_applied[:] = 0.0
        d.ctrl[:] = 0.0
        mujoco.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        # rows 0-2 linear (jacp), 3-5 angular (jacr), both in world axes: dynmanip's AXIS_NAMES
        jac = np.zeros((6, m.nv))
        mujoco.mj_jacSite(m, d, jac[:3], jac[3:], self.site)
        jdot = np.zeros((6, m.nv))
        point, body = d.site_xpos[self.site], m.site_bodyid[self.site]
        mujoco.mj_jacDot(m, d, jdot[:3], jdot[3:], point, body)
        J = jac[self.axes][:, dof]
        rotvec = Rotation.from_matrix(d.site_xmat[self.site].reshape(3, 3)).as_rotvec()
        return {
            "M": M[np.ix_(dof, dof)],
            "bias": d.qfrc_bias[dof].copy(),
            "J": J,
            "jdot_qdot": jdot[self.axes][:, dof] @ qd,
            "x": np.concatenate((d.site_xpos[self.site], rotvec))[self.axes],
            "xdd": J @ d.qacc[dof],  # J q_dd of the forward dynamics at zero torque
        }

    def terms(self, q, qd) -> dict[str, NDArray[np.float64]]:
        """M, C, G, C + G, J, jdot_qdot, x, x_vel and x_grav at (q, qd), in dynmanip's sense.

        Returns
        -------
        dict
            Keys ``M, C, G, CG, J, jdot_qdot, x, x_vel, x_grav``.
        """
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        # three separate evaluations, so that no term is a difference of two others
        weightless = self._evaluate(q, qd, gravity=False)  # C and x_vel
        rest = self._evaluate(q, np.zeros_like(qd), gravity=True)  # G and x_grav
        moving = self._evaluate(q, qd, gravity=True)  # C + G, and everything else
        return {
            "M": moving["M"],
            "C": weightless["bias"],
            "G": rest["bias"],
            "CG": moving["bias"],
            "J": moving["J"],
            "jdot_qdot": moving["jdot_qdot"],
            "x": moving["x"],
            "x_vel": weightless["xdd"] + weightless["jdot_qdot"],
            "x_grav": rest["xdd"],
        }


def build(
    arm: UrdfArm | PlanarArm,
    joints,
    robots_dir: str | None = None,
    *,
    mass_scale: dict[str, float] | None = None,
    frame_offset=(0.0, 0.0, 0.0),
    axes: tuple[int, ...] | None = None,
) -> MujocoArm:
    """The MuJoCo model of ``arm`` with the active ``joints`` (in that order).

    Parameters
    ----------
    arm : UrdfArm or PlanarArm
    joints : sequence of str
        Active joint names, e.g. a Robot's ``joint_names``; every other
        movable URDF joint must be listed in ``arm.locked``.
    robots_dir : str, optional
        example-robot-data's ``robots/`` folder (for a :class:`UrdfArm`).
    mass_scale : dict, optional
        Link name -> factor on its mass (a deliberate error).
    frame_offset : (3,) array_like
        Offset of the task site in the task frame, m (a deliberate error).
    axes : tuple of int, optional
        Task components (0-5, as dynmanip's ``AXIS_NAMES``); ``arm.axes`` by default.

    Returns
    -------
    MujocoArm
    """
    if isinstance(arm, PlanarArm):
        spec = mujoco.MjSpec.from_string(planar_mjcf(arm, mass_scale, frame_offset))
    else:
        with open(os.path.join(robots_dir, arm.urdf), encoding="utf-8") as f:
            text, root = urdf_for_mujoco(f.read(), arm.locked, mass_scale)
        movable = {j.get("name") for j in root.findall("joint") if j.get("type") != "fixed"}
        if movable != set(joints):
            raise ValueError(f"URDF joints {sorted(movable)} are not the active {list(joints)}")
        spec = mujoco.MjSpec.from_string(text)
        spec.body(_task_body(root, arm.frame)).add_site(name="task", pos=list(frame_offset))
    for joint in spec.joints:  # URDF or not: nothing but rigid bodies
        joint.armature = 0.0
        joint.damping = np.zeros_like(joint.damping)  # an array in MuJoCo 4 (nonlinear damping)
        joint.frictionloss = 0.0
    spec.option.gravity = list(arm.gravity)
    # no joint limits, contacts, springs or dampers in qacc: pure M^-1 (tau - C - G)
    off = mujoco.mjtDisableBit
    spec.option.disableflags |= off.mjDSBL_CONSTRAINT | off.mjDSBL_SPRING | off.mjDSBL_DAMPER
    model = spec.compile()
    assert not (model.dof_armature.any() or model.dof_damping.any() or model.dof_frictionloss.any())
    return MujocoArm(model, joints, arm.axes if axes is None else axes)
