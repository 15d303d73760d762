"""Matplotlib drawing of arms, acceleration polytopes and ellipsoids.

Every function takes ``ax=None`` (a new figure's axes is created then, with
axis labels), draws, and returns the axes; none calls ``plt.show()`` or saves
a file.  Accelerations can be drawn in the workspace of the arm: a point ``a``
of the polytope is drawn at ``origin + scale * a`` so that the polytope sits on
the end-effector, as in the paper's figures.

2-D data is drawn on 2-D axes and 3-D data on 3-D axes (``new_axes(3)``);
mixing them raises ``ValueError`` here rather than an error inside
``savefig``.  A planar arm's ``link_points`` (three columns, ``z = 0``) count
as 2-D.
"""

from __future__ import annotations

from collections.abc import Sequence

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
    "axes_dim",
]

POLYTOPE_FACE = "0.82"
ELLIPSOID_GRAVITY_FACE = "0.45"
ELLIPSOID_FACE_3D = "tab:orange"
"""Default face of a 3-D ellipsoid (a white surface would not show inside a polytope)."""
POLYTOPE_ALPHA_3D = 0.25
"""Default opacity of a 3-D polytope's faces, so that what is inside stays visible."""

WORKSPACE_LABELS = ("x (m)", "y (m)", "z (m)")
ACCELERATION_LABELS = (
    "x acceleration (m/s$^2$)",
    "y acceleration (m/s$^2$)",
    "z acceleration (m/s$^2$)",
)


def new_axes(dim: int = 2, *, labels: Sequence[str] | None = None):
    """A fresh figure's axes: 2-D with equal aspect, or 3-D.

    Parameters
    ----------
    dim : {2, 3}
    labels : sequence of str, optional
        Axis labels, one per axis (x, y[, z]).

    Returns
    -------
    matplotlib axes
    """
    import matplotlib.pyplot as plt

    if dim not in (2, 3):
        raise ValueError(f"dim must be 2 or 3, got {dim!r}")
    if dim == 3:
        fig = plt.figure(figsize=(6, 6))
        # Drawn in zorder, not by depth: an ellipsoid or arrows inside a translucent
        # polytope then show in front of its faces instead of flickering behind them.
        ax = fig.add_subplot(projection="3d", computed_zorder=False)
    else:
        _, ax = plt.subplots(figsize=(6, 6))
        ax.set_aspect("equal")
    if labels is not None:
        _set_labels(ax, labels)
    return ax


def axes_dim(ax) -> int:
    """3 for a 3-D (``mplot3d``) axes, else 2."""
    return 3 if getattr(ax, "name", "") == "3d" else 2


def _set_labels(ax, labels: Sequence[str]) -> None:
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    if axes_dim(ax) == 3 and len(labels) > 2:
        ax.set_zlabel(labels[2])


def _axes_for(ax, dim: int, what: str, labels: Sequence[str]):
    """``ax`` checked against the data's dimension, or new labelled axes."""
    if ax is None:
        return new_axes(dim, labels=labels)
    have = axes_dim(ax)
    if have != dim:
        hint = "new_axes(3) or projection='3d'" if dim == 3 else "new_axes(2) or plt.subplots()"
        raise ValueError(
            f"{what} is {dim}-D but the axes are {have}-D; draw it on {dim}-D axes ({hint})"
        )
    return ax


def _labels_for(origin, scale: float) -> tuple[str, ...]:
    # Drawn on the arm (an origin or a drawing scale): workspace metres; else m/s^2.
    return ACCELERATION_LABELS if origin is None and scale == 1.0 else WORKSPACE_LABELS


def _place(points: np.ndarray, origin, scale: float) -> np.ndarray:
    if origin is None:
        return points * scale
    o = check_vector("origin", origin, points.shape[-1])
    return o + points * scale


def _planar(pts: np.ndarray) -> bool:
    """Three columns with z = 0 everywhere: a planar arm's ``link_points``."""
    return pts.shape[1] == 3 and bool(np.all(np.abs(pts[:, 2]) <= 1e-12))


def plot_arm(points: ArrayLike, ax=None, *, color: str = "k", linewidth: float = 3.0, **kwargs):
    """Draw a serial arm as a polyline through its joints.

    Parameters
    ----------
    points : (k, 2) or (k, 3) array_like
        Joint positions from base to end-effector (``Robot.link_points(q)``).
        Three columns with ``z = 0`` throughout (a planar arm) are drawn in 2-D;
        other three-column points need 3-D axes.
    ax : matplotlib axes, optional
        By default new axes, 2-D or 3-D as the points need, labelled in m.
    color, linewidth
        Line style; extra keywords go to ``ax.plot``.

    Returns
    -------
    matplotlib axes

    Raises
    ------
    ValueError
        For spatial points on 2-D axes (pass ``points[:, :2]`` to draw a projection)
        or planar points on 3-D axes.
    """
    pts = check_matrix("points", points)
    if pts.shape[1] not in (2, 3):
        raise ValueError(f"points must have 2 or 3 columns, got {pts.shape[1]}")
    if ax is None:
        dim = 2 if pts.shape[1] == 2 or _planar(pts) else 3
    else:
        dim = axes_dim(ax)
        if dim == 2 and pts.shape[1] == 3 and not _planar(pts):
            raise ValueError(
                "points are 3-D (z is not 0) but the axes are 2-D; pass 3-D axes "
                "(new_axes(3)) or the two columns to draw, e.g. points[:, [0, 2]]"
            )
        if dim == 3 and pts.shape[1] == 2:
            raise ValueError("points are 2-D but the axes are 3-D; draw them on 2-D axes")
    pts = pts[:, :dim]
    ax = _axes_for(ax, dim, "the arm", WORKSPACE_LABELS)
    ax.plot(*pts.T, color=color, linewidth=linewidth, solid_capstyle="round", **kwargs)
    zorder = kwargs.get("zorder", 2) + 0.1
    ax.plot(
        *pts[:-1].T, "o", color="white", markeredgecolor=color, markersize=6, zorder=max(5, zorder)
    )
    return ax


def plot_polytope(
    polytope,
    ax=None,
    *,
    origin: ArrayLike | None = None,
    scale: float = 1.0,
    facecolor: str = POLYTOPE_FACE,
    edgecolor: str = "0.3",
    alpha: float | None = None,
    label: str | None = None,
    zorder: float = 1,
):
    """Draw a 2-D or 3-D zonotope (e.g. an :class:`~dynmanip.capability.AccelerationPolytope`).

    Parameters
    ----------
    polytope : Zonotope
    ax : matplotlib axes, optional
        By default new axes of the polytope's dimension, labelled in m/s^2
        (or in m when drawn at an ``origin`` or ``scale``).
    origin : (m,) array_like, optional
        Where zero acceleration is drawn (the end-effector position).
    scale : float
        Drawing units per m/s^2.
    facecolor, edgecolor : color
    alpha : float, optional
        Opacity of the faces: 1 in 2-D and :data:`POLYTOPE_ALPHA_3D` in 3-D by
        default, so that an ellipsoid or arrows inside stay visible.  Edges
        stay darker.
    label : str, optional
        Legend entry.
    zorder : float

    Returns
    -------
    matplotlib axes
    """
    from matplotlib.colors import to_rgba
    from matplotlib.patches import Polygon

    m = polytope.dim
    if m not in (2, 3):
        raise ValueError(f"can only draw 2-D or 3-D polytopes, got dimension {m}")
    ax = _axes_for(ax, m, "the polytope", _labels_for(origin, scale))
    verts = _place(polytope.vertices, origin, scale)
    if m == 2:
        alpha = 1.0 if alpha is None else alpha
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
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    alpha = POLYTOPE_ALPHA_3D if alpha is None else alpha
    if polytope.faces:
        polys = [verts[f] for f in polytope.faces]
        coll = Poly3DCollection(
            polys,
            facecolors=to_rgba(facecolor, alpha),
            edgecolors=to_rgba(edgecolor, min(1.0, 0.4 + alpha)),
            linewidths=0.6,
            label=label,
            zorder=zorder,
        )
        ax.add_collection3d(coll)
    else:
        ax.plot(*verts.T, color=edgecolor, label=label)
    ax.auto_scale_xyz(verts[:, 0], verts[:, 1], verts[:, 2], had_data=True)
    return ax


def plot_ellipsoid(
    ellipsoid,
    ax=None,
    *,
    origin: ArrayLike | None = None,
    scale: float = 1.0,
    facecolor: str | None = None,
    edgecolor: str = "0.2",
    alpha: float | None = None,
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
    facecolor : color, optional
        White in 2-D (the paper's cut-out), :data:`ELLIPSOID_FACE_3D` in 3-D.
    edgecolor : color
        The 2-D outline.
    alpha : float, optional
        1 in 2-D and 0.6 in 3-D by default.
    label : str, optional
        Legend entry (in 2-D and 3-D).
    zorder : float
    fill : bool
        2-D: fill the ellipse (else the outline only).

    Returns
    -------
    matplotlib axes
    """
    from matplotlib.patches import Polygon

    m = ellipsoid.dim
    ax = _axes_for(ax, m, "the ellipsoid", _labels_for(origin, scale))
    if m == 2:
        pts = _place(ellipsoid.boundary(200), origin, scale)
        ax.add_patch(
            Polygon(
                pts,
                closed=True,
                facecolor=(facecolor or "white") if fill else "none",
                edgecolor=edgecolor,
                alpha=1.0 if alpha is None else alpha,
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
        pts[..., 0],
        pts[..., 1],
        pts[..., 2],
        color=facecolor or ELLIPSOID_FACE_3D,
        alpha=0.6 if alpha is None else alpha,
        linewidth=0,
        label=label,
        zorder=zorder,
    )
    return ax


def plot_vector(
    start: ArrayLike,
    vector: ArrayLike,
    ax=None,
    *,
    scale: float = 1.0,
    color: str = "k",
    label: str | None = None,
    **kw,
):
    """Draw an arrow from ``start`` along ``scale * vector`` (2-D or 3-D).

    Parameters
    ----------
    start, vector : (m,) array_like
    ax : matplotlib axes, optional
    scale : float
        Drawing units per unit of ``vector``.
    color : color
    label : str, optional
        Legend entry (a line of the arrow's colour).
    **kw
        ``lw`` and ``zorder`` in 2-D; in 3-D, extra keywords go to ``ax.quiver``.

    Returns
    -------
    matplotlib axes
    """
    s = check_vector("start", start)
    v = check_vector("vector", vector, s.size) * scale
    ax = _axes_for(ax, s.size, "the vector", ("x", "y", "z"))
    if s.size == 2:
        lw = kw.pop("lw", 1.5)
        ax.annotate(
            "",
            xy=tuple(s + v),
            xytext=tuple(s),
            arrowprops={"arrowstyle": "->", "color": color, "lw": lw},
            zorder=kw.pop("zorder", 6),
        )
        ax.update_datalim(np.array([s, s + v]))
        if label is not None:  # annotations do not enter legends: a proxy line does
            ax.plot([], [], color=color, lw=lw, label=label)
    else:
        kw.setdefault("arrow_length_ratio", 0.2)
        kw.setdefault("linewidth", 2.0)
        kw.setdefault("zorder", 6)
        ax.quiver(*s, *v, color=color, label=label, **kw)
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
    ax = _axes_for(ax, p.size, "the point", ("x", "y", "z"))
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
