"""Figure 5 of the paper and the animation of the lift (case study C)."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np

from ._primitives import POLYTOPE_FACE, plot_arm, plot_point, plot_polytope, plot_vector

__all__ = [
    "FRAME_MARGIN",
    "animate_lift",
    "figure5",
    "frame_scale",
    "lift_frame_scales",
    "lift_scale",
    "nice_length",
    "plot_learning_curves",
]

FRAME_MARGIN = 0.1
"""Share of a workspace panel's half-width kept clear at its edges."""


def lift_scale(polytopes, idx) -> float:
    """Metres of drawing per m/s^2: half the drawn polytopes reach < 1.2 m from the tip.

    Set by the median of the extents of ``polytopes[i]`` for ``i`` in
    ``idx``, not by their maximum or the acceleration vectors: at the kick
    both are tens of times larger than elsewhere, and a common scale set by
    them would shrink the other polytopes to dots.  Frames that would not fit
    at this scale are drawn smaller (:func:`frame_scale`).
    """
    ext = np.array([float(np.abs(polytopes[i].vertices).max()) for i in idx])
    return 1.2 / max(float(np.percentile(ext, 50)), 1e-9)


def frame_scale(polytope, x, xdd, base_scale: float, half_width: float) -> float:
    """The drawing scale of one workspace panel, m per m/s^2.

    ``base_scale``, or less where needed so that the polytope and the attained
    acceleration ``xdd``, drawn at ``x + scale * a``, stay inside the panel
    ``[-half_width, half_width]^2`` less :data:`FRAME_MARGIN`.  The arrow to
    ``xdd`` is then never shortened and always ends inside the drawn polytope.
    """
    x = np.asarray(x, dtype=float)
    pts = np.vstack([polytope.vertices, np.asarray(xdd, dtype=float)])
    bound = half_width * (1.0 - FRAME_MARGIN)
    s = float(base_scale)
    for j in range(2):
        p = pts[:, j]
        room_hi, room_lo = bound - x[j], -bound - x[j]
        if np.any(p > 0):
            s = min(s, room_hi / float(p.max()))
        if np.any(p < 0):
            s = min(s, room_lo / float(p.min()))
    return max(s, 1e-6 * base_scale)


def lift_frame_scales(tr, an, idx, *, reach: float) -> np.ndarray:
    """:func:`frame_scale` of each sample in ``idx`` for panels of half-width reach + 0.4 m."""
    base = lift_scale(an.polytopes, idx)
    return np.array(
        [frame_scale(an.polytopes[i], tr.x[i], tr.xdd[i], base, reach + 0.4) for i in idx]
    )


def nice_length(target: float) -> float:
    """The largest of 1, 2, 5 x 10^k not above ``target`` (for scale bars)."""
    if not target > 0:
        return 1.0
    e = 10.0 ** math.floor(math.log10(target))
    return max(m * e for m in (1.0, 2.0, 5.0) if m * e <= target * (1 + 1e-12))


def _scale_bar(ax, scale: float, lim: float, avoid, *, fontsize: float = 8) -> float:
    """A bar of a round number of m/s^2 in the corner farthest from ``avoid`` (points
    already drawn); returns its length in m/s^2."""
    length = nice_length(0.9 / scale)
    w = length * scale
    corners = [(sx, sy) for sy in (-1, 1) for sx in (1, -1)]

    def clearance(corner):
        sx, sy = corner
        box = np.array([[sx * 0.93 * lim - (w if sx > 0 else -w) / 2, sy * 0.8 * lim]])
        return float(np.min(np.linalg.norm(np.asarray(avoid) - box, axis=1)))

    sx, sy = max(corners, key=clearance)
    x1 = sx * 0.93 * lim
    x0 = x1 - sx * w
    y = sy * 0.86 * lim
    ax.plot([x0, x1], [y, y], color="k", lw=2.0, solid_capstyle="butt", zorder=9)
    ax.text(
        x1, y + (0.06 if sy < 0 else -0.06) * lim, f"{length:g} m/s$^2$",
        ha="right" if sx > 0 else "left", va="bottom" if sy < 0 else "top",
        fontsize=fontsize, zorder=9,
    )  # fmt: skip
    return length


def _legend_handles():
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    def dot(face, label, size=7, marker="o"):
        return Line2D(
            [], [], ls="none", marker=marker, markersize=size, markerfacecolor=face,
            markeredgecolor="k", label=label,
        )  # fmt: skip

    return [
        Patch(facecolor=POLYTOPE_FACE, edgecolor="0.3", label="acceleration polytope"),
        Line2D(
            [],
            [],
            color="k",
            lw=1.6,
            marker=">",
            markevery=[1],
            markersize=5,
            label="attained acceleration ẍ (arrow, line)",
        ),  # fmt: skip
        Line2D([], [], color="0.6", lw=1.0, label="end-effector path so far"),
        dot("k", "end-effector", 6),
        dot("k", "base", 5, "s"),
        dot("white", "ẍ = 0 (close-ups)", 6),
        dot("0.45", "polytope centre ẍ_bias", 5),
        dot("k", "attained ẍ", 4),
    ]


def _workspace_panel(ax, tr, an, i, label, arm, scale, lim):
    x = tr.x[i]
    ax.set_aspect("equal")
    ax.plot(tr.x[: i + 1, 0], tr.x[: i + 1, 1], color="0.6", lw=1.0, zorder=1)
    pts = arm(tr.q[i])
    plot_arm(pts, ax, linewidth=2.5, zorder=2)
    # Over the arm but translucent: a thin polytope along a link stays visible, so does the link.
    plot_polytope(an.polytopes[i], ax, origin=x, scale=scale, alpha=0.75, zorder=4)
    ax.plot([0], [0], "s", color="k", markersize=5, zorder=6)
    plot_vector(x, scale * tr.xdd[i], ax, color="k", lw=1.6, zorder=7)
    plot_point(x, ax, size=6, zorder=8)
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_xticks([])
    ax.set_yticks([])
    drawn = np.vstack([pts, x + scale * an.polytopes[i].vertices, x + scale * tr.xdd[i]])
    _scale_bar(ax, scale, lim, np.vstack([drawn, tr.x[: i + 1]]))
    head = f"t = {tr.t[i]:.2f} s" + (f": {label}" if label else "")
    ax.set_title(f"{head}\n|ẍ| = {np.linalg.norm(tr.xdd[i]):.3g} m/s$^2$", fontsize=9)
    for patch in ax.patches:
        patch.set_clip_on(True)


def _closeup_panel(ax, tr, an, i):
    ax.set_aspect("equal")
    P = an.polytopes[i]
    a = tr.xdd[i]
    plot_polytope(P, ax, zorder=2)
    ax.plot([0.0, a[0]], [0.0, a[1]], color="k", lw=1.2, zorder=6)
    ax.plot([a[0]], [a[1]], "o", color="k", markersize=4, zorder=7)
    plot_point(np.zeros(2), ax, size=6, facecolor="white", zorder=8)
    plot_point(P.center, ax, size=5, facecolor="0.45", edgecolor="k")
    pts = np.vstack([P.vertices, a])
    size = float(np.ptp(P.vertices, axis=0).max())
    near = np.linalg.norm(P.center) < 2.0 * size
    if near:  # zero acceleration is near: show it
        pts = np.vstack([pts, [[0.0, 0.0]]])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    c, half = 0.5 * (lo + hi), 0.6 * float(np.max(hi - lo)) + 1e-9
    ax.set_xlim(c[0] - half, c[0] + half)
    ax.set_ylim(c[1] - half, c[1] + half)
    ax.tick_params(labelsize=7.5)
    ax.set_xlabel("ẍ$_1$ (m/s$^2$)", fontsize=8, labelpad=1)
    if not near:  # point at where zero acceleration lies, and say how far
        u = -c / np.linalg.norm(c)
        t = half / float(np.max(np.abs(u)))
        tip, tail = c + 0.95 * t * u, c + 0.62 * t * u
        ax.annotate(
            "", xy=tuple(tip), xytext=tuple(tail),
            arrowprops={"arrowstyle": "-|>", "color": "0.25", "lw": 1.2}, zorder=9,
        )  # fmt: skip
        ax.text(
            0.5, 0.97 if u[1] < 0 else 0.03,
            f"ẍ = 0: {np.linalg.norm(P.center):.0f} m/s$^2$ away (arrow)",
            transform=ax.transAxes, ha="center", va="top" if u[1] < 0 else "bottom",
            fontsize=7.5, color="0.25",
        )  # fmt: skip


def figure5(tr, an, frames, arm, *, reach: float, payload: float, columns: int = 4):
    """Figure 5: frames of the lift with the polytope and the attained acceleration.

    The frames are laid out ``columns`` to a row, each as two panels.  Above:
    the arm at that time, the path of the end-effector so far, the acceleration
    polytope (gray) drawn at the end-effector and the attained acceleration as
    an arrow from the end-effector to its point in the polytope.  Each panel has
    a scale bar: the scale is common (:func:`lift_scale`) except where the polytope
    or the arrow would leave the panel, and is then reduced just enough
    (:func:`frame_scale`).  Below: a close-up of the polytope in acceleration
    coordinates, with the attained acceleration, the polytope's centre x_bias
    and zero acceleration (or an arrow toward it where it lies far outside).

    Parameters
    ----------
    tr : Trajectory
        The simulated lift (with ``x`` and ``xdd``).
    an : TrajectoryAnalysis
        Its analysis (the polytope at each sample).
    frames : sequence of (int, str)
        Sample index and label of each frame.
    arm : callable
        ``arm(q)`` -> (k, 2) points of the arm's joints and end-effector.
    reach : float
        The arm's reach in m (the panels show +- reach + 0.4).
    payload : float
        In kg, for the title.
    columns : int
        Frames per row.

    Returns
    -------
    matplotlib figure
    """
    import matplotlib.pyplot as plt

    idx = [i for i, _ in frames]
    scales = lift_frame_scales(tr, an, idx, reach=reach)
    k = len(idx)
    cols = min(columns, k)
    rows = -(-k // cols)
    height = 4.9 * rows + 1.9
    fig = plt.figure(figsize=(2.6 * cols, height))
    outer = fig.add_gridspec(
        rows, 1, hspace=0.2, left=0.07, right=0.98, top=1 - 1.0 / height, bottom=1.0 / height
    )
    lim = reach + 0.4
    for n, ((i, label), s) in enumerate(zip(frames, scales)):
        r, c = divmod(n, cols)
        inner = outer[r].subgridspec(2, cols, height_ratios=[1.1, 1.0], hspace=0.12, wspace=0.3)
        _workspace_panel(fig.add_subplot(inner[0, c]), tr, an, i, label, arm, s, lim)
        close = fig.add_subplot(inner[1, c])
        _closeup_panel(close, tr, an, i)
        if c == 0:
            close.set_ylabel("ẍ$_2$ (m/s$^2$)", fontsize=8)
    fig.legend(
        handles=_legend_handles(), loc="lower center", ncol=4, fontsize=8.5, frameon=False,
        bbox_to_anchor=(0.5, 0.1 / height),
    )  # fmt: skip
    fig.suptitle(
        f"Fig. 5: raising a {payload:g} kg payload to the unstable equilibrium.  Upper panels: "
        "the arm, its acceleration polytope drawn at the end-effector\nand the attained "
        "acceleration; the bar gives each panel's scale (smaller where the polytope would "
        "leave the panel).  Lower panels: close-ups, m/s$^2$.",
        fontsize=9.5,
        y=1 - 0.15 / height,
        va="top",
    )
    return fig


def animate_lift(tr, an, arm, path, *, reach: float, frames: int = 80, fps: int = 16) -> Path:
    """Write a GIF of the lift with the polytope and acceleration vector moving with the arm.

    Arguments as for :func:`figure5`; ``path`` is the GIF file.  Each frame is
    drawn at its :func:`frame_scale` with a scale bar, so the arrow always
    ends in the polytope.  Returns the path.
    """
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.patches import Polygon

    idx = np.unique(np.linspace(0, len(tr) - 1, frames).round().astype(int))
    base = lift_scale(an.polytopes, range(len(tr)))
    lim = reach + 0.4
    fig, ax = plt.subplots(figsize=(4.0, 4.0), dpi=80)
    fig.subplots_adjust(left=0.02, right=0.98, bottom=0.02, top=0.98)
    ax.set_aspect("equal")
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_xticks([])
    ax.set_yticks([])
    (path_line,) = ax.plot([], [], color="0.6", lw=0.8)
    poly = Polygon(np.zeros((3, 2)), closed=True, facecolor="0.82", edgecolor="0.3", zorder=2)
    ax.add_patch(poly)
    (links,) = ax.plot([], [], "-o", color="k", lw=2.5, markersize=4, mfc="white", zorder=4)
    (vec,) = ax.plot([], [], color="k", lw=1.4, zorder=5)
    (tip,) = ax.plot([], [], "o", color="k", markersize=5, zorder=6)
    ax.plot([0], [0], "s", color="k", markersize=5)
    label = ax.text(0.03, 0.97, "", transform=ax.transAxes, fontsize=10, va="top")
    (bar,) = ax.plot([], [], color="k", lw=2.0, solid_capstyle="butt")
    bar_text = ax.text(0, -lim * 0.8, "", ha="center", va="bottom", fontsize=9)

    def draw(f):
        i = int(idx[f])
        pts = arm(tr.q[i])
        x = tr.x[i]
        s = frame_scale(an.polytopes[i], x, tr.xdd[i], base, lim)
        poly.set_xy(x + s * an.polytopes[i].vertices)
        links.set_data(pts[:, 0], pts[:, 1])
        end = x + s * tr.xdd[i]
        vec.set_data([x[0], end[0]], [x[1], end[1]])
        tip.set_data([x[0]], [x[1]])
        path_line.set_data(tr.x[: i + 1, 0], tr.x[: i + 1, 1])
        label.set_text(f"t = {tr.t[i]:.2f} s\n|ẍ| = {np.linalg.norm(tr.xdd[i]):.3g} m/s²")
        length = nice_length(0.9 / s)
        x1 = lim * 0.93
        bar.set_data([x1 - length * s, x1], [-lim * 0.86, -lim * 0.86])
        bar_text.set_position((x1 - 0.5 * length * s, -lim * 0.8))
        bar_text.set_text(f"{length:g} m/s²")
        return poly, links, vec, tip, path_line, label, bar, bar_text

    anim = FuncAnimation(fig, draw, frames=len(idx), blit=False)
    anim.save(str(path), writer=PillowWriter(fps=fps))
    plt.close(fig)
    return Path(path)


def plot_learning_curves(
    curves, *, label: str = "seeds", ylabel: str = "best cost so far", log: bool = True, ax=None
):
    """Median and range of the best cost against rollouts over several search runs.

    Parameters
    ----------
    curves : sequence of (rollouts, best_cost) pairs of (g_i,) arrays
        One pair per run (``SearchResult.history_rollouts`` and ``.history``); each
        run's best cost is carried forward after its last generation.
    label : str, default "seeds"
        What the runs are, for the legend.
    ylabel : str, default "best cost so far"
    log : bool, default True
        Logarithmic y axis.
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib Axes
        The median as a line, the range (min to max) as a shaded band, each run thin.
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(6.4, 3.6))
    curves = [(np.asarray(r, float), np.asarray(c, float)) for r, c in curves if len(r)]
    if not curves:
        raise ValueError("curves must hold at least one run with a generation")
    grid = np.linspace(0.0, max(r[-1] for r, _ in curves), 200)
    ys = []
    for r, c in curves:
        idx = np.searchsorted(r, grid, side="right") - 1
        y = np.where(idx >= 0, c[np.clip(idx, 0, None)], np.nan)
        ys.append(y)
        ax.plot(r, c, color="0.7", lw=0.6, drawstyle="steps-post")
    Y = np.array(ys)
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns before the first gen
        lo, med, hi = np.nanmin(Y, 0), np.nanmedian(Y, 0), np.nanmax(Y, 0)
    ax.fill_between(grid, lo, hi, color="C0", alpha=0.25, label=f"range over {len(curves)} {label}")
    ax.plot(grid, med, color="C0", lw=2, label="median")
    ax.set_xlabel("rollouts")
    ax.set_ylabel(ylabel)
    if log:
        ax.set_yscale("log")
    ax.legend(loc="best")
    return ax
