"""The URDF's visual meshes, found safely and placed on their links.

:func:`read_visuals` lists the ``<visual><geometry><mesh>`` elements of a URDF
file with their link, pose and scale.  A mesh is used only where the file's
own package ships it: ``package://NAME/...`` resolves to the directory named
``NAME`` above the URDF file, a relative path to the URDF's directory, and
either must stay inside the package (the URDF's directory and its parent)
after symbolic links are resolved, exist, and have a mesh suffix.  Nothing
else is opened: a URDF naming ``/etc/passwd`` or ``../../secret.stl`` gets
its links drawn as segments.  :func:`load_meshes` reads the files that passed
with :mod:`trimesh` (installed with the ``[explore]`` extra; COLLADA files
need ``pycollada``, also in the extra) and thins each to a few thousand
triangles (:mod:`._simplify`).
"""

from __future__ import annotations

import logging
import math
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ._simplify import MAX_FACES, simplify_mesh

__all__ = ["MESH_SUFFIXES", "Visual", "load_meshes", "read_visuals", "resolve_mesh"]

log = logging.getLogger("dynmanip.explore")

MESH_SUFFIXES = (".stl", ".dae", ".obj", ".ply", ".glb", ".gltf", ".off")
"""Files that are read as meshes; any other suffix is not opened."""

MAX_MESH_BYTES = 64 * 2**20
"""Largest mesh file read (64 MiB)."""


@dataclass(frozen=True)
class Visual:
    """One mesh of a URDF link.

    Attributes
    ----------
    link : str
        The link (a frame of the robot model).
    path : Path
        The mesh file, resolved and checked.
    origin : (4, 4) ndarray
        Pose of the mesh in the link's frame (a rigid transform).
    scale : (3,) ndarray
        The ``<mesh scale>``, applied to the mesh's vertices.
    color : tuple of int or None
        RGB from the visual's ``<material><color>``, if any.
    """

    link: str
    path: Path
    origin: NDArray[np.float64]
    scale: NDArray[np.float64]
    color: tuple[int, int, int] | None = None


def _floats(text: str | None, count: int, default: float) -> list[float]:
    if text is None:
        return [default] * count
    try:
        values = [float(v) for v in text.split()]
    except ValueError:
        return [default] * count
    if len(values) == 1 and count == 3:
        values = values * 3
    if len(values) != count or not all(math.isfinite(v) for v in values):
        return [default] * count
    return values


def _pose(origin) -> NDArray[np.float64]:
    """The transform of a URDF ``<origin xyz rpy>`` (fixed-axis roll, pitch, yaw)."""
    xyz = _floats(None if origin is None else origin.get("xyz"), 3, 0.0)
    r, p, y = _floats(None if origin is None else origin.get("rpy"), 3, 0.0)
    cr, sr, cp, sp = math.cos(r), math.sin(r), math.cos(p), math.sin(p)
    cy, sy = math.cos(y), math.sin(y)
    T = np.eye(4)
    T[:3, :3] = [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
    T[:3, 3] = xyz
    return T


def resolve_mesh(filename: str, urdf_path: str | os.PathLike) -> Path | None:
    """The mesh file a URDF names, if it lies inside the URDF's package; else None.

    Parameters
    ----------
    filename : str
        As written in ``<mesh filename=...>``: ``package://NAME/rest``,
        ``file://...`` or a path relative to the URDF file.
    urdf_path : path-like
        The URDF file.

    Returns
    -------
    Path or None
        The resolved file, or None when it is outside the package, missing,
        too large, or not a mesh by its suffix.
    """
    urdf = Path(urdf_path).resolve()
    roots = [urdf.parent, urdf.parent.parent]
    if filename.startswith("package://"):
        name, _, rest = filename[len("package://") :].partition("/")
        base = next((d for d in urdf.parents if d.name == name), None)
        if base is None or not rest:
            return None
        roots.append(base)
        candidate = base / rest
    elif filename.startswith("file://"):
        candidate = Path(filename[len("file://") :])
    else:
        candidate = urdf.parent / filename
    try:
        path = candidate.resolve()
    except (OSError, RuntimeError):
        return None
    if not any(path.is_relative_to(root) for root in roots):
        return None
    if path.suffix.lower() not in MESH_SUFFIXES or not path.is_file():
        return None
    if path.stat().st_size > MAX_MESH_BYTES:
        return None
    return path


def read_visuals(urdf_path: str | os.PathLike, links) -> list[Visual]:
    """The mesh visuals of the links ``links`` in a URDF file, resolved safely.

    Visuals that are primitives (box, cylinder, sphere) or whose mesh does
    not pass :func:`resolve_mesh` are left out (and logged).

    Parameters
    ----------
    urdf_path : path-like
    links : collection of str
        The links of the robot model (others are ignored).
    """
    try:
        root = ET.parse(urdf_path).getroot()
    except (OSError, ET.ParseError) as exc:
        log.warning("no meshes: cannot read %s (%s)", Path(urdf_path).name, exc)
        return []
    colors = {}
    for mat in root.findall("material"):
        c = mat.find("color")
        if mat.get("name") and c is not None:
            colors[mat.get("name")] = c.get("rgba")
    known = set(links)
    out = []
    for link in root.findall("link"):
        name = link.get("name", "")
        if name not in known:
            continue
        for vis in link.findall("visual"):
            mesh = vis.find("geometry/mesh")
            if mesh is None or not mesh.get("filename"):
                continue
            path = resolve_mesh(mesh.get("filename"), urdf_path)
            if path is None:
                log.warning("link %s: mesh %r is not used (outside the package, missing or "
                            "not a mesh file)", name, mesh.get("filename"))  # fmt: skip
                continue
            T = _pose(vis.find("origin"))
            scale = np.array(_floats(mesh.get("scale"), 3, 1.0))
            mat = vis.find("material")
            rgba = None
            if mat is not None:
                c = mat.find("color")
                rgba = c.get("rgba") if c is not None else colors.get(mat.get("name", ""))
            color = None
            if rgba:
                r, g, b, _ = _floats(rgba, 4, -1.0)
                if min(r, g, b) >= 0:
                    color = tuple(int(round(255 * min(v, 1.0))) for v in (r, g, b))
            out.append(Visual(name, path, T, scale, color))
    return out


def load_meshes(
    visuals: list[Visual], max_faces: int | None = MAX_FACES
) -> list[tuple[Visual, object]]:
    """Each visual with its mesh read by trimesh; visuals that fail to load are left out.

    Parameters
    ----------
    visuals : list of Visual
    max_faces : int or None
        Triangles kept per mesh (:func:`~._simplify.simplify_mesh`: a browser
        without a GPU draws every triangle in software); None keeps the file's.

    Returns
    -------
    list of (Visual, trimesh.Trimesh)
    """
    try:
        import trimesh
    except ImportError:
        log.warning("no meshes: trimesh is not installed (pip install 'dynmanip[explore]')")
        return []
    out = []
    for v in visuals:
        try:
            mesh = trimesh.load(str(v.path), force="mesh")
        except Exception as exc:  # trimesh raises many kinds on a bad or unsupported file
            log.warning("link %s: cannot read mesh %s (%s)", v.link, v.path.name, exc)
            continue
        if getattr(mesh, "faces", None) is None or len(mesh.faces) == 0:
            continue
        if not np.allclose(v.scale, 1.0):
            mesh.apply_transform(np.diag([*v.scale, 1.0]))
        if max_faces is not None:
            mesh = simplify_mesh(mesh, max_faces)
        out.append((v, mesh))
    return out
