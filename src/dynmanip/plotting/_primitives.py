"""Matplotlib drawing of arms, acceleration polytopes and ellipsoids.

Every function takes ``ax=None`` (a new figure's axes is created then), draws,
and returns the axes; none calls ``plt.show()`` or saves a file.  Accelerations
can be drawn in the workspace of the arm: a point ``a`` of the polytope is
drawn at ``origin + scale * a`` so that the polytope sits on the end-effector,
as in the paper's figures.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .._validation import check_matrix, check_vector

__all__ = [
    "plot_arm",
    "plot_polytope",
    "plot_ellipsoid",
    "plot_vector",
    "plot_point",
    "new_axes",
]

POLYTOPE_FACE = "0.82"
ELLIPSOID_GRAVITY_FACE = "0.45"


def new_axes(dim: int = 2):
    """A fresh figure's axes: 2-D with equal aspect, or 3-D."""
    import matplotlib.pyplot as plt

    if dim == 3:
        fig = plt.figure(figsize=(6, 6))
        return fig.add_subplot(projection="3d")
    _, ax = plt.subplots(figsize=(6, 6))
    ax.set_aspect("equal")
    return ax


def _place(points: np.ndarray, origin, scale: float) -> np.ndarray:
    if origin is None:
        return points * scale
    o = check_vector("origin", origin, points.shape[-1])
    return o + points * scale


def plot_arm(points: ArrayLike, ax=None, *, color: str = "k", linewidth: float = 3.0, **kwargs):
    """Draw a serial arm as a polyline through its joints.

    Parameters
    ----------
    points : (k, 2) or (k, 3) array_like
        Joint positions from base to end-effector (``Robot.link_points(q)``,
        restricted to the plotted axes).
    ax : matplotlib axes, optional
    color, linewidth
        Line style; extra keywords go to ``ax.plot``.

    Returns
    -------
    matplotlib axes
    """
    pts = check_matrix("points", points)
    ax = new_axes(pts.shape[1]) if ax is None else ax
    coords = pts.T
    ax.plot(*coords, color=color, linewidth=linewidth, solid_capstyle="round", **kwargs)
    ax.plot(*pts[:-1].T, "o", color="white", markeredgecolor=color, markersize=6, zorder=5)
    return ax


def plot_polytope(
    polytope,
    ax=None,
    *,
    origin: ArrayLike | None = None,
    scale: float = 1.0,
    facecolor: str = POLYTOPE_FACE,
    edgecolor: str = "0.3",
    alpha: float = 1.0,
    label: str | None = None,
    zorder: float = 1,
):
    """Draw a 2-D or 3-D zonotope (e.g. an :class:`~dynmanip.capability.AccelerationPolytope`).

    Parameters
    ----------
    polytope : Zonotope
    ax : matplotlib axes, optional
    origin : (m,) array_like, optional
        Where zero acceleration is drawn (the end-effector position).
    scale : float
        Drawing units per m/s^2.

    Returns
    -------
    matplotlib axes
    """
    from matplotlib.patches import Polygon

    m = polytope.dim
    ax = new_axes(m) if ax is None else ax
    verts = _place(polytope.vertices, origin, scale)
    if m == 2:
        if polytope.rank == 2:
            ax.add_patch(
                Polygon(
                    verts,
                    closed=True,
                    facecolor=facecolor,
                    edgecolor=edgecolor,
                    alpha=alpha,
                    label=label,
                    zorder=zorder,
                )
            )
        else:  # a segment or a point
            ax.plot(*verts.T, color=edgecolor, linewidth=2, label=label, zorder=zorder)
        ax.update_datalim(verts)
        ax.autoscale_view()
        return ax
    if m == 3:
        from mpl_toolkits.mplot3d.art3d import Poly3DCollection

        if polytope.faces:
            polys = [verts[f] for f in polytope.faces]
            coll = Poly3DCollection(
                polys, facecolor=facecolor, edgecolor=edgecolor, alpha=alpha, label=label
            )
            ax.add_collection3d(coll)
        else:
            ax.plot(*verts.T, color=edgecolor, label=label)
        ax.auto_scale_xyz(verts[:, 0], verts[:, 1], verts[:, 2], had_data=True)
        return ax
    raise ValueError(f"can only draw 2-D or 3-D polytopes, got dimension {m}")


def plot_ellipsoid(
    ellipsoid,
    ax=None,
    *,
    origin: ArrayLike | None = None,
    scale: float = 1.0,
    facecolor: str = "white",
    edgecolor: str = "0.2",
    alpha: float = 1.0,
    label: str | None = None,
    zorder: float = 2,
    fill: bool = True,
):
    """Draw a 2-D ellipse or a 3-D ellipsoid surface.

    Parameters
    ----------
    ellipsoid : Ellipsoid
    ax : matplotlib axes, optional
    origin, scale
        As for :func:`plot_polytope`.

    Returns
    -------
    matplotlib axes
    """
    from matplotlib.patches import Polygon

    ax = new_axes(ellipsoid.dim) if ax is None else ax
    if ellipsoid.dim == 2:
        pts = _place(ellipsoid.boundary(200), origin, scale)
        ax.add_patch(
            Polygon(
                pts,
                closed=True,
                facecolor=facecolor if fill else "none",
                edgecolor=edgecolor,
                alpha=alpha,
                label=label,
                zorder=zorder,
            )
        )
        ax.update_datalim(pts)
        ax.autoscale_view()
        return ax
    X, Y, Z = ellipsoid.surface(24)
    pts = _place(np.stack([X, Y, Z], axis=-1), origin, scale)
    ax.plot_surface(
        pts[..., 0], pts[..., 1], pts[..., 2], color=facecolor, alpha=alpha, linewidth=0
    )
    return ax


def plot_vector(
    start: ArrayLike, vector: ArrayLike, ax=None, *, scale: float = 1.0, color: str = "k", **kw
):
    """Draw an arrow from ``start`` along ``scale * vector`` (2-D) or a line (3-D)."""
    s = check_vector("start", start)
    v = check_vector("vector", vector, s.size) * scale
    ax = new_axes(s.size) if ax is None else ax
    if s.size == 2:
        ax.annotate(
            "",
            xy=tuple(s + v),
            xytext=tuple(s),
            arrowprops={"arrowstyle": "->", "color": color, "lw": kw.pop("lw", 1.5)},
            zorder=kw.pop("zorder", 6),
        )
        ax.update_datalim(np.array([s, s + v]))
    else:
        ax.plot(*np.array([s, s + v]).T, color=color, **kw)
    return ax


def plot_point(
    point: ArrayLike,
    ax=None,
    *,
    facecolor: str = "k",
    edgecolor: str = "k",
    size: float = 7,
    label: str | None = None,
    zorder: float = 7,
):
    """Mark a point with a small circle, as in the paper's figure captions."""
    p = check_vector("point", point)
    ax = new_axes(p.size) if ax is None else ax
    ax.plot(
        *p[:, None],
        "o",
        markerfacecolor=facecolor,
        markeredgecolor=edgecolor,
        markersize=size,
        label=label,
        zorder=zorder,
    )
    return ax
