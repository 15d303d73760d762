"""The page's 3-D scene: nodes made once, then updated in place from each Frame.

:class:`Scene` adds every node the explorer draws when the page is built
(empty meshes, a zero-length line) and :meth:`Scene.draw` only assigns the
new vertices, points and poses of a :class:`~._model.Frame`.  viser sends a
property only when its value changed, so the triangles of the ellipsoids and
the ball (fixed icospheres) go to the browser once, and a move sends the
moved vertices alone; no node is removed and added again.

Rendering choices for browsers without a GPU (WebGL in software), where a
frame's cost grows with the pixels each shader covers and with the triangles:
no shadows, no image-based lighting (each a pass per frame), the grid drawn as
thin lines rather than viser's grid plane (a lit shader over the whole floor),
the translucent fills toon-shaded (cheaper than the physically based default,
and most of the frame), lines in screen pixels (viser draws a world-thickness
line twice) and the URDF's meshes thinned (:mod:`._simplify`).
"""

from __future__ import annotations

import math

import numpy as np

from ._model import Explorer, Frame, nice_scale

__all__ = ["COLORS", "Scene", "grid_segments"]

COLORS = {
    "arm": (40, 40, 40),
    "polytope": (70, 130, 220),
    "edges": (20, 50, 120),
    "ellipsoid": (235, 125, 30),
    "gravity": (120, 120, 120),
    "ball": (30, 170, 80),
    "x_grav": (30, 80, 230),
    "x_vel": (10, 10, 10),
    "direction": (200, 0, 200),
}

GRID_COLORS = ((215, 215, 215), (150, 150, 150))
"""Grid lines, then the two axes through the origin."""

GRID_LINE = {"thickness": 1.0, "thickness_units": "screen"}


def SCREEN_LINE(pixels: float) -> dict:  # noqa: N802 - reads like the GRID_LINE constant
    """Keywords of a line ``pixels`` wide on screen, whatever the zoom."""
    return {"thickness": pixels, "thickness_units": "screen"}


FILLS = (("polytope", 0.35), ("gravity", 0.3), ("ellipsoid", 0.35), ("ball", 0.35))
"""The translucent meshes and their opacities."""


def grid_segments(half: float, step: float, z: float = 0.0):
    """A square grid in the plane z = ``z``, from -``half`` to ``half`` (m) on x and y.

    Returns
    -------
    lines : (k, 2, 3) ndarray
        Segments every ``step`` m, parallel to x and to y, but the two axes.
    axes : (2, 2, 3) ndarray
        The x and y axes across the grid.
    """
    n = int(half // step)
    ticks = step * np.arange(-n, n + 1)
    ticks = ticks[np.abs(ticks) > 0.5 * step]
    ones = np.ones_like(ticks)
    along_x = np.stack(
        [
            np.column_stack([-half * ones, ticks, z * ones]),
            np.column_stack([half * ones, ticks, z * ones]),
        ],
        axis=1,
    )
    along_y = along_x[:, :, [1, 0, 2]]
    axes = np.array([[[-half, 0.0, z], [half, 0.0, z]], [[0.0, -half, z], [0.0, half, z]]])
    return np.concatenate([along_x, along_y]).astype(np.float32), axes.astype(np.float32)


class Scene:
    """The scene nodes of one viser server, drawn from :class:`Frame` objects.

    Parameters
    ----------
    server : viser.ViserServer
    explorer : Explorer
    meshes : list of (Visual, trimesh.Trimesh)
        The URDF visuals, in the order of ``explorer.visual_links``.
    q : (n,) ndarray
        The starting positions (to frame the view).
    scale : float
        The starting drawing scale, m per m/s^2.
    """

    def __init__(self, server, explorer: Explorer, meshes, q, scale: float) -> None:
        import viser.transforms

        self._so3 = viser.transforms.SO3
        self.server, self.explorer = server, explorer
        scene = server.scene
        arm = explorer.robot.link_points(q)
        length = float(np.linalg.norm(np.diff(arm, axis=0), axis=1).sum()) or 1.0
        self.length = length
        w = 0.012 * length
        scene.set_up_direction("+y" if explorer.planar else "+z")
        # Shadows cost most of a frame in a software renderer (no GPU), and say nothing here.
        scene.configure_default_lights(enabled=True, cast_shadow=False)
        scene.configure_environment_map(None)  # image-based lighting: a second costly pass
        # The grid as thin lines, not viser's grid: its shader (lit, shadowed, over the whole
        # plane) took about half of each frame in a software renderer.
        half = (2.0 if explorer.planar else 1.5) * length
        depth = -0.01 if explorer.planar else 0.0
        lines, axes = grid_segments(half, nice_scale(length / 4), depth)
        scene.add_line_segments("/grid/lines", lines, GRID_COLORS[0], **GRID_LINE)
        scene.add_line_segments("/grid/axes", axes, GRID_COLORS[1], **GRID_LINE)
        # Toon shading: a cheaper fragment shader than the default physically based one,
        # where most of a software renderer's frame goes to these translucent fills.
        kw = {"side": "double", "material": "toon3", "cast_shadow": False, "receive_shadow": False}
        empty_v, empty_f = np.zeros((3, 3), np.float32), np.array([[0, 1, 2]], np.uint32)
        self.fills = {
            name: scene.add_mesh_simple(
                f"/capability/{name}", empty_v, empty_f, color=COLORS[name], opacity=opacity, **kw
            )
            for name, opacity in FILLS
        }
        seg = np.zeros((1, 2, 3), np.float32)
        # Lines in screen pixels: viser draws a line of world thickness twice (a core and an
        # alpha-blended antialiasing fringe), a pass a software renderer pays every frame.
        self.edges = scene.add_line_segments(
            "/capability/edges", seg, COLORS["edges"], **SCREEN_LINE(1.5)
        )
        self.direction = scene.add_line_segments(
            "/capability/direction", seg, COLORS["direction"], **SCREEN_LINE(3.0)
        )
        self.arrows = scene.add_arrows(
            "/capability/arrows",
            np.zeros((2, 2, 3), np.float32) + [[[0, 0, 0], [0, 0, 1e-3]]],
            np.array([COLORS["x_grav"], COLORS["x_vel"]], dtype=np.uint8),
            shaft_radius=0.35 * w,
            head_radius=0.9 * w,
            head_length=2.5 * w,
        )
        self.links = scene.add_line_segments(
            "/arm/links", seg, COLORS["arm"], **SCREEN_LINE(2.0 if meshes else 6.0)
        )
        self.ee = scene.add_icosphere("/arm/end_effector", radius=1.2 * w, color=(0, 0, 0))
        self.visuals = []
        for i, (visual, mesh) in enumerate(meshes):
            if visual.color is not None:
                h = scene.add_mesh_simple(
                    f"/arm/visual/{i}",
                    np.asarray(mesh.vertices),
                    np.asarray(mesh.faces),
                    color=visual.color,
                )
            else:
                h = scene.add_mesh_trimesh(f"/arm/visual/{i}", mesh)
            self.visuals.append(h)
        self._set_initial_camera(q, scale)

    def _set_initial_camera(self, q, scale: float) -> None:
        """Frame the arm and its polytope, centred in the scene beside the docked control panel:
        head-on for a planar arm, from the front-right else."""
        ex, cam, L = self.explorer, self.server.initial_camera, self.length
        f = ex.frame(q, np.zeros(ex.robot.n), scale=scale)
        arm = ex.arm_extent(q)
        pts = np.vstack([arm, f.polytope.vertices]) if not f.polytope.empty else arm
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        center, size = 0.5 * (lo + hi), float(np.max(hi - lo)) or L
        if ex.planar:
            x, y = float(center[0]), float(center[1])
            cam.look_at = (x, y, 0.0)
            cam.position = (x, y, 3.2 * size)
            cam.up = (0.0, 1.0, 0.0)
            cam.fov = math.radians(30.0)
        else:
            view = np.array([1.1, -1.3, 0.7]) * size
            look = center
            cam.look_at = tuple(float(c) for c in look)
            cam.position = tuple(float(c) for c in look + view)
            cam.up = (0.0, 0.0, 1.0)

    def draw(self, f: Frame, show: dict[str, bool]) -> None:
        """Move the nodes to the frame ``f``; ``show`` switches the optional layers.

        Call it inside ``server.atomic()`` so that the browser applies one frame at once.
        """
        f32 = np.float32
        for name, mesh, key in (
            ("polytope", f.polytope, "polytope"),
            ("ellipsoid", f.ellipsoid, "ellipsoids"),
            ("gravity", f.ellipsoid_gravity_only, "ellipsoids"),
            ("ball", f.ball, "ball"),
        ):
            node = self.fills[name]
            if mesh.empty or not show[key]:
                node.visible = False
                continue
            node.vertices = mesh.vertices.astype(f32)
            node.faces = mesh.faces.astype(np.uint32)  # sent only when the topology changed
            node.visible = True
        edges = f.polytope_edges
        self.edges.visible = show["polytope"] and edges.shape[0] > 0
        if edges.shape[0]:
            self.edges.points = edges.astype(f32)
        self.arrows.points = f.arrows.astype(f32)
        self.arrows.visible = show["arrows"]
        line = f.direction_line
        self.direction.visible = bool(np.linalg.norm(line[0, 1] - line[0, 0]) > 0)
        self.direction.points = line.astype(f32)
        self.links.points = np.stack([f.arm[:-1], f.arm[1:]], axis=1).astype(f32)
        self.ee.position = tuple(f.arm[-1])
        for h, T in zip(self.visuals, f.link_poses):
            h.position = tuple(T[:3, 3])
            h.wxyz = tuple(self._so3.from_matrix(T[:3, :3]).wxyz)
