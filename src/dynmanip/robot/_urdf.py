"""Reading a URDF file faithfully, before pinocchio builds a model from it.

pinocchio's URDF parser (urdfdom) is lenient where a silent mistake changes
the answer: a mass written ``"1,5"`` or ``"2.5kg"`` makes the link massless,
an inertia that no body can have is accepted, and a ``continuous`` joint
becomes a joint with two position coordinates.  :func:`read_urdf` checks the
XML first, with plain :mod:`xml.etree`, and either refuses the file with one
line naming the link or joint and the problem, or returns the text pinocchio
should parse together with what it found (:class:`UrdfDescription`).

What is supported, and what is refused (and why), is listed in the README's
robot section; in short:

* ``revolute`` and ``prismatic`` joints; ``continuous`` joints are read as
  revolute joints without position limits (one angle in, one angle out);
* ``mimic`` joints follow their leader (``q = multiplier * q_leader +
  offset``): the arm has one joint, and one torque limit, per leader;
* ``fixed`` joints merge their links into the parent;
* ``floating`` and ``planar`` joints are refused unless locked: dynmanip
  analyses fixed-base arms;
* every number of an ``<inertial>``, ``<origin>``, ``<axis>``, ``<limit>`` and
  ``<mimic>`` must be a finite decimal number;
* the inertials of links that move must be physically possible (a mass
  ``>= 0``, an inertia that is positive semi-definite with principal moments
  obeying the triangle inequality ``a + b >= c``), unless
  ``allow_invalid_inertia`` is set; links fixed to the world do not change
  the dynamics and are not checked.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from .._grammar import is_decimal

__all__ = ["RobotModelError", "UrdfDescription", "read_urdf", "INERTIA_TOLERANCE"]

INERTIA_TOLERANCE = 1e-9
"""Relative slack of the inertia checks (of the trace), for values rounded in the file."""

POINT_MASS_TOLERANCE = 1e-12
"""Absolute slack of the inertia checks per kg of mass, m^2 (a radius of gyration of 1 um):
a point mass written with round-off in its products of inertia is a point mass."""

MAX_URDF_BYTES = 64 * 2**20
"""Largest URDF file read (64 MiB): real arms are a few hundred kB."""


_SUPPORTED = {"revolute", "prismatic", "continuous", "fixed"}
_BASE_JOINTS = {"floating", "planar"}


class RobotModelError(ValueError):
    """A robot description that cannot be used (unreadable URDF, unknown frame, ...)."""


@dataclass(frozen=True)
class UrdfDescription:
    """What :func:`read_urdf` found in a URDF file.

    Attributes
    ----------
    xml : str
        The text pinocchio should parse (``continuous`` joints rewritten as
        unbounded ``revolute`` ones).
    name : str
        The robot's name.
    continuous : tuple of str
        Joints that were ``continuous`` in the file.
    mimic : dict of str to str
        Mimic joints and the joints they follow.
    base_joints : dict of str to str
        ``floating`` / ``planar`` joints and their type.
    links_without_mass : tuple of str
        Links with no ``<inertial>`` or a zero mass.
    impossible_inertias : dict of str to str
        Links whose inertial no body can have, and why (a negative mass, an
        inertia that is not positive semi-definite or violates the triangle
        inequality).  Whether that matters depends on whether the link moves:
        see :func:`~dynmanip.robot._models.urdf_model`.
    """

    xml: str
    name: str
    continuous: tuple[str, ...]
    mimic: dict[str, str]
    base_joints: dict[str, str]
    links_without_mass: tuple[str, ...]
    impossible_inertias: dict[str, str]


def _numbers(element: ET.Element, attribute: str, count: int, where: str) -> list[float] | None:
    """The ``count`` numbers of ``element.attribute`` (None if absent); refuses anything else."""
    text = element.get(attribute)
    if text is None:
        return None
    # urdfdom drops an <inertial> whose mass reads "2.5 ": one number means no spaces at all
    fields = text.split() if count > 1 else [text]
    if len(fields) != count or not all(is_decimal(f) for f in fields):
        expected = "a number" if count == 1 else f"{count} numbers"
        raise RobotModelError(
            f"{where}: <{element.tag} {attribute}={text!r}> is not {expected} "
            "(decimal, '.' as the decimal point, no units)"
        )
    values = [float(f) for f in fields]
    if not all(np.isfinite(values)):
        raise RobotModelError(f"{where}: <{element.tag} {attribute}={text!r}> is not finite")
    return values


def _check_origin(parent: ET.Element, where: str) -> None:
    origin = parent.find("origin")
    if origin is not None:
        _numbers(origin, "xyz", 3, where)
        _numbers(origin, "rpy", 3, where)


def _inertia_problem(mass: float, tensor: np.ndarray) -> str | None:
    """Why ``mass`` and the inertia ``tensor`` (3, 3) about the centre of mass are impossible."""
    if mass < 0:
        return f"negative mass {mass:g} kg"
    slack = INERTIA_TOLERANCE * float(np.trace(np.abs(tensor))) + POINT_MASS_TOLERANCE * mass
    moments = np.linalg.eigvalsh(tensor)
    if moments[0] < -slack:
        return f"inertia is not positive semi-definite (principal moments {_fmt(moments)})"
    a, b, c = moments
    if a + b < c - slack:
        return (
            f"principal moments {_fmt(moments)} violate the triangle inequality "
            f"({a:.6g} + {b:.6g} < {c:.6g})"
        )
    return None


def _fmt(values) -> str:
    return "[" + ", ".join(f"{v:.6g}" for v in values) + "]"


def _check_link(link: ET.Element) -> tuple[bool, str | None]:
    """Check a link's inertial: (whether the link has mass, why its inertial is impossible)."""
    where = f"link {link.get('name')!r}"
    inertial = link.find("inertial")
    if inertial is None:
        return False, None
    _check_origin(inertial, where)
    mass_el, inertia_el = inertial.find("mass"), inertial.find("inertia")
    mass = _numbers(mass_el, "value", 1, where) if mass_el is not None else None
    if mass is None:
        raise RobotModelError(f"{where}: <inertial> has no <mass value=...>")
    names = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    values = dict.fromkeys(names, 0.0)
    if inertia_el is not None:
        for key in names:
            got = _numbers(inertia_el, key, 1, where)
            if got is not None:
                values[key] = got[0]
    tensor = np.array(
        [
            [values["ixx"], values["ixy"], values["ixz"]],
            [values["ixy"], values["iyy"], values["iyz"]],
            [values["ixz"], values["iyz"], values["izz"]],
        ]
    )
    return mass[0] > 0 or bool(np.any(tensor)), _inertia_problem(mass[0], tensor)


def _check_joint(joint: ET.Element) -> str:
    """Check a joint's numbers; returns its type."""
    name, kind = joint.get("name"), joint.get("type")
    where = f"joint {name!r}"
    if kind not in _SUPPORTED | _BASE_JOINTS:
        raise RobotModelError(f"{where}: unknown joint type {kind!r}")
    _check_origin(joint, where)
    axis = joint.find("axis")
    if axis is not None:
        xyz = _numbers(axis, "xyz", 3, where)
        if xyz is not None and kind != "fixed" and not any(xyz):
            raise RobotModelError(f"{where}: <axis xyz={axis.get('xyz')!r}> is the zero vector")
    limit = joint.find("limit")
    if limit is not None:
        for key in ("effort", "velocity", "lower", "upper"):
            _numbers(limit, key, 1, where)
    mimic = joint.find("mimic")
    if mimic is not None:
        _numbers(mimic, "multiplier", 1, where)
        _numbers(mimic, "offset", 1, where)
    return kind


def _unbounded_revolute(joint: ET.Element) -> None:
    """Rewrite a ``continuous`` joint as a ``revolute`` one without position limits."""
    joint.set("type", "revolute")
    limit = joint.find("limit")
    if limit is None:
        limit = ET.SubElement(joint, "limit", {"effort": "0", "velocity": "0"})
    # pinocchio reads these as "no limit" (|limit| > 1e10 is reported as infinite)
    limit.set("lower", "-1e300")
    limit.set("upper", "1e300")


def read_urdf(path: str) -> UrdfDescription:
    """Check a URDF file and return what pinocchio should parse.

    Parameters
    ----------
    path : str
        The URDF file.

    Raises
    ------
    RobotModelError
        One line naming the file and the first problem: missing, too large or
        not XML; not a ``<robot>``; a number that does not parse; an
        unknown joint type; a zero joint axis; a mimic joint following a
        joint that does not exist.
    """
    if not os.path.isfile(path):
        raise RobotModelError(f"URDF file not found: {path}")
    size = os.path.getsize(path)
    if size > MAX_URDF_BYTES:
        raise RobotModelError(
            f"URDF {path} is {size / 2**20:.0f} MiB; the limit is {MAX_URDF_BYTES // 2**20} MiB"
        )
    try:
        # utf-8-sig: a byte-order mark is not part of the document
        with open(path, encoding="utf-8-sig") as f:
            text = f.read()
        root = ET.fromstring(text)
    except (ET.ParseError, UnicodeDecodeError) as exc:
        raise RobotModelError(f"cannot parse URDF {path}: {exc}") from None
    if root.tag != "robot":
        raise RobotModelError(f"URDF {path}: the root element is <{root.tag}>, not <robot>")
    if root.find("link") is None:
        raise RobotModelError(f"URDF {path} has no <link> (an unexpanded xacro file?)")
    try:
        description = _describe(root, text)
    except RobotModelError as exc:
        raise RobotModelError(f"URDF {path}: {exc}") from None
    return description


def _describe(root: ET.Element, text: str) -> UrdfDescription:
    massless, impossible = [], {}
    for link in root.findall("link"):  # children of <robot> only: not <transmission><joint>
        name = str(link.get("name"))
        has_mass, problem = _check_link(link)
        if not has_mass:
            massless.append(name)
        if problem:
            impossible[name] = problem
    joints = root.findall("joint")
    names = {j.get("name") for j in joints}
    continuous, mimic, base = [], {}, {}
    for joint in joints:
        kind = _check_joint(joint)
        name = str(joint.get("name"))
        if kind == "continuous":
            continuous.append(name)
            _unbounded_revolute(joint)
        elif kind in _BASE_JOINTS:
            base[name] = kind
        element = joint.find("mimic")
        if element is not None:
            leader = element.get("joint")
            if leader not in names:
                raise RobotModelError(f"joint {name!r} mimics {leader!r}, which is not a joint")
            mimic[name] = str(leader)
    return UrdfDescription(
        # the file's own text unless a joint was rewritten (tostring drops comments, renames
        # namespace prefixes: harmless for the parser, but no reason to risk it)
        xml=ET.tostring(root, encoding="unicode") if continuous else text,
        name=str(root.get("name", "")),
        continuous=tuple(continuous),
        mimic=mimic,
        base_joints=base,
        links_without_mass=tuple(massless),
        impossible_inertias=impossible,
    )
