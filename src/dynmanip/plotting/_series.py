"""Figures of the command-line tools: capability along a trajectory, the polytope at an
instant, and the distribution of r* over a workspace sweep."""

from __future__ import annotations

import numpy as np

from ._primitives import new_axes, plot_ellipsoid, plot_point, plot_polytope, plot_vector

__all__ = ["capability_vs_time_figure", "polytope_figure", "radius_histogram_figure"]


def capability_vs_time_figure(t, result, *, instants=(), title: str = ""):
    """r*, |x_vel| and |x_grav| over time (the paper's Fig. 6a for any arm).

    Parameters
    ----------
    t : (T,) array_like
        Times in s.
    result : BatchAnalysis
        One row per time.
    instants : sequence of int
        Rows to mark with dotted lines.
    title : str

    Returns
    -------
    matplotlib figure
    """
    import matplotlib.pyplot as plt

    t = np.asarray(t, dtype=float)
    fig, ax = plt.subplots(figsize=(7, 3.6))
    ax.plot(t, result.radius, color="0.55", lw=2.2, label="acceleration radius r*")
    ax.plot(t, np.linalg.norm(result.x_grav, axis=1), color="C0", lw=1.0, label="|x_grav|")
    ax.plot(t, np.linalg.norm(result.x_vel, axis=1), color="k", lw=1.8, label="|x_vel|")
    for k, i in enumerate(instants):  # one legend entry for all of them
        label = "polytope drawn (polytope_t*.png)" if k == 0 else None
        ax.axvline(t[i], color="C3", lw=0.8, ls=":", label=label)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("acceleration (m/s$^2$)")
    ax.set_title(title, fontsize=9)
    ax.set_xlim(t[0], t[-1])
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=8, loc="best")
    return fig


def polytope_figure(a, axis_names, *, title: str = ""):
    """The polytope, ellipsoid, x_vel and x_grav of one state in acceleration coordinates.

    Every element has a legend entry; the arrows' lengths are given there, and
    an arrow shorter than 3 % of the plot is marked with a dot at its tip
    (it is drawn to scale, so it may be hard to see).  In 3-D the polytope is
    translucent so the ellipsoid (orange) and the arrows inside show.

    Parameters
    ----------
    a : CapabilityAnalysis
        Of a 2-D or 3-D task.
    axis_names : sequence of str
        Names of the task axes, for the labels.
    title : str

    Returns
    -------
    matplotlib figure
    """
    m = a.polytope.dim
    labels = [f"{c} acceleration (m/s$^2$)" for c in axis_names]
    ax = new_axes(m, labels=labels)
    fig = ax.figure
    fig.set_size_inches(7.0, 6.4)
    plot_polytope(a.polytope, ax, label="acceleration polytope (gravity + velocity)")
    ellipsoid_label = "weighted ellipsoid (gravity + velocity)"
    if m == 3:
        plot_ellipsoid(a.ellipsoid, ax, label=ellipsoid_label)
    else:
        plot_ellipsoid(a.ellipsoid, ax, label=ellipsoid_label, fill=False, edgecolor="C1")
    plot_point(np.zeros(m), ax, label="zero acceleration", size=6)
    V = a.polytope.vertices
    lim = np.abs(V).max() * 1.1 if V.size else 1.0
    for vec, color, name in ((a.x_vel, "k", "x_vel"), (a.x_grav, "C0", "x_grav")):
        size = float(np.linalg.norm(vec))
        small = size < 0.03 * lim
        text = f"{name}: {size:.3g} m/s$^2$" + (" (short: dot at its tip)" if small else "")
        plot_vector(np.zeros(m), vec, ax, color=color, label=text)
        if small:
            plot_point(vec, ax, facecolor=color, edgecolor=color, size=4)
    ax.set_title(title, fontsize=9)
    if m == 3:
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_zlim(-lim, lim)
        ax.set_box_aspect((1, 1, 1))
        ax.legend(loc="upper left", bbox_to_anchor=(0.0, 1.0), fontsize=8)
    else:
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, fontsize=8)
    return fig


def radius_histogram_figure(result):
    """Histogram of r* at rest and moving over a :class:`~dynmanip.sweep.SweepResult`."""
    import matplotlib.pyplot as plt

    st = result.stats
    edges = st.edges
    centers = 0.5 * (edges[:-1] + edges[1:])
    width = np.diff(edges)
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    ax.bar(centers, st.hist_static, width=width, color="0.7", label="at rest (qd = 0)")
    ax.step(
        edges,
        np.append(st.hist_moving, st.hist_moving[-1:]),
        where="post",
        color="C3",
        lw=1.8,
        label=f"moving, |qd| = {result.spec.speed:g} rad/s",
    )
    ax.axvline(result.global_radius, color="C3", ls="--", lw=1)
    ax.axvline(result.global_radius_static, color="0.4", ls="--", lw=1)
    ax.set_xlabel("acceleration radius r* (m/s$^2$)")
    ax.set_ylabel("states")
    ax.set_title(
        f"{result.robot}: r* over {result.spec.count} states "
        f"(dashed: min, the global acceleration radius)",
        fontsize=9,
    )
    ax.legend(fontsize=8)
    ax.set_xlim(edges[0], edges[-1])
    return fig
