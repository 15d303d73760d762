"""Fewer triangles for the URDF's visual meshes, so that a browser without a GPU draws them.

Visual meshes are made for offline rendering: the Panda's eleven have 135 000
triangles, and a software WebGL renderer (SwiftShader, on a machine without a
GPU) spent about 190 ms of each 240 ms frame on them.  :func:`simplify_mesh`
clusters the vertices on a regular grid (all vertices in a cell merge into
their mean; triangles whose corners merge vanish), with the cell grown until
the mesh has at most ``max_faces`` triangles.  It needs only numpy and keeps
the shape to within about one cell (a few millimetres on the Panda's links)
and the colours (the texture or material colour per vertex, averaged per cell).
"""

from __future__ import annotations

import numpy as np

__all__ = ["MAX_FACES", "simplify_mesh"]

MAX_FACES = 2500
"""Triangles kept per visual mesh by default (the Panda: 135 000 -> about 20 000)."""

_GROWTH = 1.25
"""Factor by which the cell grows between attempts."""


def _vertex_colors(mesh):
    """(v, 4) uint8 colours per vertex, or None when the mesh has no colour of its own."""
    visual = getattr(mesh, "visual", None)
    if visual is None or visual.kind is None:
        return None
    try:
        if visual.kind == "texture":  # sampled at each vertex (or the material's colour)
            visual = visual.to_color()
        colors = np.asarray(visual.vertex_colors)
    except Exception:  # trimesh raises several kinds for a texture it cannot sample
        return None
    if colors.ndim == 1:  # one colour for the whole mesh
        colors = np.broadcast_to(colors, (len(mesh.vertices), colors.size))
    if colors.shape[0] != len(mesh.vertices):
        return None
    return colors


def _cluster(vertices, faces, cell: float):
    """Vertex clustering on a grid of size ``cell``.

    Returns
    -------
    inverse : (v,) ndarray of int
        The cluster of each input vertex.
    faces : (k, 3) ndarray of int
        The triangles that keep three distinct clusters, each once, in their
        original winding.
    source : (k,) ndarray of int
        The input triangle each comes from.
    """
    keys = np.floor(vertices / cell).astype(np.int64)
    _, inverse = np.unique(keys, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    f = inverse[faces]
    source = np.flatnonzero((f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2]))
    _, first = np.unique(np.sort(f[source], axis=1), axis=0, return_index=True)
    source = source[np.sort(first)]
    return inverse, f[source], source


def _normals(vertices, faces):
    """(k, 3) unnormalised normals of the triangles (by their winding)."""
    v = vertices[faces]
    return np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])


def simplify_mesh(mesh, max_faces: int = MAX_FACES):
    """``mesh`` with at most ``max_faces`` triangles (itself when it has no more).

    Parameters
    ----------
    mesh : trimesh.Trimesh
    max_faces : int
        Largest number of triangles kept (at least 1).

    Returns
    -------
    trimesh.Trimesh
        A new mesh, with per-vertex colours when ``mesh`` has colours.
    """
    import trimesh

    if max_faces < 1:
        raise ValueError(f"max_faces must be at least 1, not {max_faces}")
    if len(mesh.faces) <= max_faces:
        return mesh
    vertices = np.asarray(mesh.vertices, dtype=float)
    faces = np.asarray(mesh.faces)
    extent = float(np.max(np.ptp(vertices, axis=0)))
    if not np.isfinite(extent) or extent <= 0:
        return mesh
    # A surface of n triangles on a grid of cell c has about 2 A / c^2 of them: start there.
    area = float(getattr(mesh, "area", 0.0)) or extent**2
    cell = float(np.sqrt(2.0 * area / max_faces))
    while True:
        inverse, kept, source = _cluster(vertices, faces, cell)
        if len(kept) <= max_faces or cell > extent:
            break
        cell *= _GROWTH
    counts = np.bincount(inverse).astype(float)[:, None]
    merged = np.zeros((counts.shape[0], 3))
    np.add.at(merged, inverse, vertices)
    merged /= counts
    # a sliver whose corners moved past each other turns its back to the viewer (a dark
    # speck on a light link): drop the triangles that face away from the ones they replace
    facing = np.einsum("ij,ij->i", _normals(merged, kept), _normals(vertices, faces[source]))
    kept = kept[facing > 0]
    colors = _vertex_colors(mesh)
    if colors is not None:
        summed = np.zeros((counts.shape[0], colors.shape[1]))
        np.add.at(summed, inverse, colors.astype(float))
        colors = np.clip(np.rint(summed / counts), 0, 255).astype(np.uint8)
    # keep only the cells that some triangle uses (the others' triangles all vanished)
    used, kept = np.unique(kept, return_inverse=True)
    kept = kept.reshape(-1, 3)
    colors = None if colors is None else colors[used]
    return trimesh.Trimesh(merged[used], kept, vertex_colors=colors, process=False)
