"""Figure 5 of the paper and the animation of the lift (case study C)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ._primitives import plot_arm, plot_point, plot_polytope, plot_vector

__all__ = ["MAX_ARROW", "animate_lift", "figure5", "lift_scale"]


def lift_scale(polytopes, idx) -> float:
    """Metres of drawing per m/s^2: half the drawn polytopes reach < 1.2 m from the tip.

    Set by the median of the extents of ``polytopes[i]`` for ``i`` in
    ``idx``, not by their maximum or the acceleration vectors: at the kick
    both are tens of times larger than elsewhere, and a common scale set by
    them would shrink the other polytopes to dots.  Vectors longer than
    :data:`MAX_ARROW` are drawn shortened and labelled.
    """
    ext = np.array([float(np.abs(polytopes[i].vertices).max()) for i in idx])
    return 1.2 / max(float(np.percentile(ext, 50)), 1e-9)


MAX_ARROW = 1.0
"""Longest acceleration arrow drawn in the workspace panels, m of drawing."""


def _arrow(xdd, scale: float) -> tuple[np.ndarray, bool]:
    v = scale * np.asarray(xdd)
    length = float(np.linalg.norm(v))
    if length > MAX_ARROW:
        return v * (MAX_ARROW / length), True
    return v, False


def figure5(tr, an, frames, arm, *, reach: float, payload: float):
    """Figure 5: frames of the lift with the polytope and the attained acceleration.

    Upper row: the arm at each frame's time, its acceleration polytope
    (gray) drawn at the end-effector and the attained acceleration as a
    vector from the end-effector, at a common scale.  Lower row: close-ups
    of each polytope in acceleration coordinates (m/s^2), with the attained
    acceleration, x_bias (the polytope's centre) and zero acceleration.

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

    Returns
    -------
    matplotlib figure
    """
    import matplotlib.pyplot as plt

    idx = [i for i, _ in frames]
    scale = lift_scale(an.polytopes, idx)
    k = len(idx)
    fig, axes = plt.subplots(2, k, figsize=(2.1 * k, 5.2), gridspec_kw={"height_ratios": [1.4, 1]})
    for col, (i, label) in enumerate(frames):
        ax = axes[0, col]
        ax.set_aspect("equal")
        pts = arm(tr.q[i])
        x = tr.x[i]
        plot_arm(pts, ax, linewidth=2.5)
        plot_polytope(an.polytopes[i], ax, origin=x, scale=scale, alpha=0.85, zorder=4)
        plot_point(x, ax, size=6, zorder=8)
        arrow, short = _arrow(tr.xdd[i], scale)
        plot_vector(x, arrow, ax, color="k", lw=1.4)
        if short:
            end = x + arrow
            ax.annotate(
                f"{np.linalg.norm(tr.xdd[i]):.0f} m/s$^2$\n(shortened)",
                xy=tuple(end),
                xytext=(3, 3),
                textcoords="offset points",
                fontsize=6,
            )
        lim = reach + 0.4
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(f"t = {tr.t[i]:.2f} s" + (f"\n{label}" if label else "\n"), fontsize=8)
        ax.plot([0], [0], "s", color="k", markersize=5)
        for patch in ax.patches:
            patch.set_clip_on(True)

        close = axes[1, col]
        close.set_aspect("equal")
        P = an.polytopes[i]
        plot_polytope(P, close, zorder=2)
        a = tr.xdd[i]
        close.plot([0.0, a[0]], [0.0, a[1]], color="k", lw=1.2, zorder=6)
        close.plot([a[0]], [a[1]], "o", color="k", markersize=3, zorder=7)
        plot_point(np.zeros(2), close, size=4, facecolor="white")
        plot_point(P.center, close, size=3, facecolor="0.3", edgecolor="0.3")
        pts = np.vstack([P.vertices, a])
        size = float(np.ptp(P.vertices, axis=0).max())
        if np.linalg.norm(P.center) < 2.0 * size:  # zero acceleration is near: show it
            pts = np.vstack([pts, [[0.0, 0.0]]])
        else:
            close.text(
                0.02, 0.02, "0 off panel", transform=close.transAxes, fontsize=6, color="0.3"
            )
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        c, half = 0.5 * (lo + hi), 0.55 * float(np.max(hi - lo)) + 1e-9
        close.set_xlim(c[0] - half, c[0] + half)
        close.set_ylim(c[1] - half, c[1] + half)
        close.tick_params(labelsize=6)
    axes[1, 0].set_ylabel("close-up, m/s$^2$", fontsize=8)
    fig.suptitle(
        f"Raising a {payload:g} kg payload: polytope (gray) and attained "
        f"acceleration (arrow); upper row drawn at {scale * 100:.2g} cm per m/s$^2$, "
        f"base at the square",
        fontsize=10,
    )
    fig.tight_layout()
    return fig


def animate_lift(tr, an, arm, path, *, reach: float, frames: int = 80, fps: int = 16) -> Path:
    """Write a GIF of the lift with the polytope and acceleration vector moving with the arm.

    Arguments as for :func:`figure5`; ``path`` is the GIF file.  Returns the path.
    """
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.patches import Polygon

    idx = np.unique(np.linspace(0, len(tr) - 1, frames).round().astype(int))
    scale = lift_scale(an.polytopes, range(len(tr)))
    reach = reach + 0.4
    fig, ax = plt.subplots(figsize=(4.0, 4.0), dpi=72)
    ax.set_aspect("equal")
    ax.set_xlim(-reach, reach)
    ax.set_ylim(-reach, reach)
    ax.set_xticks([])
    ax.set_yticks([])
    (path_line,) = ax.plot([], [], color="0.75", lw=0.8)
    poly = Polygon(np.zeros((3, 2)), closed=True, facecolor="0.82", edgecolor="0.3", zorder=2)
    ax.add_patch(poly)
    (links,) = ax.plot([], [], "-o", color="k", lw=2.5, markersize=4, mfc="white", zorder=4)
    (vec,) = ax.plot([], [], color="k", lw=1.4, zorder=5)
    (tip,) = ax.plot([], [], "o", color="k", markersize=5, zorder=6)
    label = ax.text(0.03, 0.95, "", transform=ax.transAxes, fontsize=9, va="top")

    def draw(f):
        i = int(idx[f])
        pts = arm(tr.q[i])
        x = tr.x[i]
        poly.set_xy(x + scale * an.polytopes[i].vertices)
        links.set_data(pts[:, 0], pts[:, 1])
        end = x + _arrow(tr.xdd[i], scale)[0]
        vec.set_data([x[0], end[0]], [x[1], end[1]])
        tip.set_data([x[0]], [x[1]])
        path_line.set_data(tr.x[: i + 1, 0], tr.x[: i + 1, 1])
        label.set_text(f"t = {tr.t[i]:.2f} s")
        return poly, links, vec, tip, path_line, label

    anim = FuncAnimation(fig, draw, frames=len(idx), blit=False)
    anim.save(str(path), writer=PillowWriter(fps=fps))
    plt.close(fig)
    return Path(path)
