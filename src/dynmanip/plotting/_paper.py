"""The paper's figures, drawn from the data of the case studies (Figs. 1-4 and 6)."""

from __future__ import annotations

import numpy as np

from ._primitives import (
    ELLIPSOID_GRAVITY_FACE,
    new_axes,
    plot_arm,
    plot_ellipsoid,
    plot_point,
    plot_polytope,
)

__all__ = [
    "figure1",
    "figure2",
    "figure3",
    "figure4",
    "figure6",
    "plot_capability_sweep",
    "plot_posture_panel",
]


def figure1(result, arm_points, *, scale: float = 0.02):
    """Figure 1: the arm, its polytope and ellipsoids drawn at the end-effector.

    Parameters
    ----------
    result : CapabilityAnalysis
        Of a planar arm.
    arm_points : (k, 2) array_like
        The arm's joints and end-effector (``robot.link_points(q)[:, :2]``).
    scale : float
        Accelerations are drawn at ``x + scale * a`` (m per m/s^2); the top
        and right axes read in m/s^2 relative to the end-effector.

    Returns
    -------
    matplotlib figure
    """
    import matplotlib.pyplot as plt

    x = result.terms.x
    fig, ax = plt.subplots(figsize=(6.4, 6.0))
    ax.set_aspect("equal")
    plot_polytope(result.polytope, ax, origin=x, scale=scale, label="polytope (gravity + velocity)")
    # Gravity-only ellipsoid first, the fully corrected one as a white cut-out on top, so the
    # dark crescent that stays visible is the displacement due to velocity.
    plot_ellipsoid(
        result.ellipsoid_gravity_only,
        ax,
        origin=x,
        scale=scale,
        facecolor="0.45",
        edgecolor="0.2",
        label="ellipsoid, gravity only",
    )
    plot_ellipsoid(
        result.ellipsoid,
        ax,
        origin=x,
        scale=scale,
        facecolor="white",
        edgecolor="0.2",
        label="ellipsoid, gravity + velocity",
        zorder=3,
    )
    plot_arm(arm_points, ax, color="k", zorder=8)
    plot_point(x, ax, facecolor="k", label="end-effector", zorder=9)
    plot_point(
        x + scale * result.polytope.centroid, ax, facecolor="white", label="polytope centroid"
    )
    plot_point(
        x + scale * result.ellipsoid_gravity_only.center,
        ax,
        facecolor="0.55",
        label="gravity-only ellipsoid centre",
    )
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    sec_x = ax.secondary_xaxis(
        "top", functions=(lambda v: (v - x[0]) / scale, lambda a: x[0] + a * scale)
    )
    sec_y = ax.secondary_yaxis(
        "right", functions=(lambda v: (v - x[1]) / scale, lambda a: x[1] + a * scale)
    )
    sec_x.set_xlabel(r"$\ddot x_1$ relative to the end-effector (m/s$^2$)")
    sec_y.set_ylabel(r"$\ddot x_2$ (m/s$^2$)")
    q, qd = result.terms.q, result.terms.qd
    ax.set_title(
        f"q = [{', '.join(f'{v:.4g}' for v in q)}] rad, "
        + r"$\dot q$"
        + f" = [{', '.join(f'{v:g}' for v in qd)}] rad/s",
        fontsize=10,
        pad=36,
    )
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, fontsize=8, frameon=False)
    ax.margins(0.05)
    return fig


def figure2(data, *, mark_speed: float | None = None):
    """Figure 2: r*, |x_vel| and |x_grav| against |qd| along a :class:`~dynmanip.VelocitySweep`.

    Returns the figure.
    """
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    ax.plot(data.speed, data.radius, color="0.55", linewidth=2.0, label=r"$r^*$")
    ax.plot(
        data.speed,
        np.linalg.norm(data.x_grav, axis=1),
        color="0.7",
        linewidth=1.0,
        label=r"$\|\ddot x_{grav}\|$",
    )
    ax.plot(
        data.speed,
        np.linalg.norm(data.x_vel, axis=1),
        color="k",
        linewidth=2.5,
        label=r"$\|\ddot x_{vel}\|$",
    )
    if mark_speed is not None:
        ax.annotate(
            "",
            xy=(mark_speed, 0),
            xytext=(mark_speed, -8),
            arrowprops={"arrowstyle": "->", "color": "k"},
            annotation_clip=False,
        )
        ax.text(mark_speed, -9, r"$\omega = 1$", ha="center", va="top", fontsize=8)
    ax.set_xlim(0, data.speed[-1])
    ax.set_ylim(0, None)
    ax.set_xlabel(r"$\|\dot q\|$ (rad/s)")
    ax.set_ylabel(r"acceleration (m/s$^2$)")
    ax.legend(loc="upper left", fontsize=8)
    return fig


def plot_posture_panel(a, arm_points, ax=None, *, scale: float = 0.005, title: str | None = None):
    """One panel of Fig. 3: the arm, its acceleration polytope and ellipsoids, and the
    largest acceleration along the analysis's direction as a line from the end-effector.

    Accelerations are drawn at ``x + scale * a`` with ``x`` the end-effector.
    At rest (``qd = 0``) the polytope and the (white) ellipsoid are corrected
    for gravity.  Moving, they are corrected for velocity and gravity, and the
    gravity-only ellipsoid is superimposed in dark grey, as in the paper's Fig. 1.

    Parameters
    ----------
    a : CapabilityAnalysis
        Of a planar arm, with a direction.
    arm_points : (k, 2) array_like
        The arm's joints and end-effector.
    ax : matplotlib axes, optional
    scale : float
        m of drawing per m/s^2.
    title : str, optional

    Returns
    -------
    matplotlib axes
    """
    ax = new_axes(2) if ax is None else ax
    x = a.terms.x
    moving = bool(np.any(a.terms.qd != 0))
    plot_polytope(a.polytope, ax, origin=x, scale=scale, alpha=0.85, label="acceleration polytope")
    plot_ellipsoid(
        a.ellipsoid,
        ax,
        origin=x,
        scale=scale,
        facecolor="white",
        label="ellipsoid, same correction as the polytope",
    )
    if moving:
        plot_ellipsoid(
            a.ellipsoid_gravity_only,
            ax,
            origin=x,
            scale=scale,
            facecolor=ELLIPSOID_GRAVITY_FACE,
            alpha=0.75,
            zorder=3,
            label="ellipsoid, gravity only (robot at rest)",
        )
    plot_arm(arm_points, ax, zorder=0.5)  # under the (translucent) polytope
    t = a.directional.max
    d = a.directional.direction
    if t is not None:
        end = x + scale * t * d
        ax.plot(
            [x[0], end[0]],
            [x[1], end[1]],
            color="k",
            linewidth=2.2,
            zorder=6,
            label="largest leftward acceleration",
        )
        ax.plot(*end, marker="|", color="k", markersize=12, markeredgewidth=2, zorder=6)
    plot_point(
        a.polytope.centroid * scale + x, ax, facecolor="white", size=6, label="polytope centroid"
    )
    if moving:
        plot_point(
            a.ellipsoid_gravity_only.center * scale + x, ax, facecolor="0.6", edgecolor="k",
            size=6, label="gravity-only ellipsoid centre",
        )  # fmt: skip
    plot_point(x, ax, facecolor="k", size=6, label="end-effector")
    ax.set_aspect("equal")
    if title:
        ax.set_title(title, fontsize=9)
    return ax


def plot_capability_sweep(
    q1,
    static_accel,
    moving_accel,
    ax=None,
    *,
    marks=(),
    q1_range=None,
    moving_blocked=None,
):
    """Fig. 4: largest acceleration along the direction against q1, stationary and moving.

    Parameters
    ----------
    q1 : (k,) array_like
        Joint-1 angles, rad.
    static_accel, moving_accel : (k,) array_like
        m/s^2; NaN where the line misses the polytope (gaps).
    ax : matplotlib axes, optional
    marks : sequence of (q1, value, label)
        Configurations to point at with small arrows (the paper marks those
        of Fig. 3).
    q1_range : (2,) array_like, optional
        Ends of the self-motion, drawn as dashed lines.
    moving_blocked : (k,) bool array_like, optional
        Where zero acceleration is outside the moving polytope (shaded).

    Returns
    -------
    matplotlib axes
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(7, 4))
    q1 = np.asarray(q1, dtype=float)
    if moving_blocked is not None:
        blocked = np.asarray(moving_blocked, dtype=bool)
        ax.fill_between(
            q1,
            0,
            1,
            where=blocked,
            transform=ax.get_xaxis_transform(),
            color="0.92",
            linewidth=0,
            label="moving: cannot hold the end-effector still",
        )
    ax.plot(q1, static_accel, color="0.6", linewidth=1.8, label="stationary")
    ax.plot(q1, moving_accel, color="k", linewidth=1.4, label="moving (q̇1 = 1 rad/s)")
    for xq, yv, label in marks:
        ax.annotate(
            label,
            xy=(xq, yv),
            xytext=(xq, yv + 0.08 * np.nanmax(moving_accel)),
            ha="center",
            fontsize=9,
            arrowprops={"arrowstyle": "->", "lw": 1.0},
        )
    if q1_range is not None:
        for v in q1_range:
            ax.axvline(v, color="0.4", linestyle="--", linewidth=0.8)
    ax.set_xlabel("joint 1 position q1 (rad)")
    ax.set_ylabel("max leftward acceleration (m/s²)")
    ax.set_ylim(bottom=0)
    return ax


def figure3(panels, *, scale: float = 0.005, x_range=(-0.6, 1.45), y_range=(-0.12, 1.22)):
    """Fig. 3: four posture panels in a 2 x 2 grid with a shared legend and a scale bar.

    Parameters
    ----------
    panels : sequence of (title, CapabilityAnalysis, arm_points)
        In reading order (a), (b), (c), (d).
    scale : float
        m of drawing per m/s^2.

    Returns
    -------
    matplotlib figure
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(10, 7.2), sharex=True, sharey=True)
    for ax, (title, a, arm) in zip(axes.flat, panels):
        plot_posture_panel(a, arm, ax, scale=scale, title=title)
    ax0 = axes[1, 0]
    x0, y0 = 1.0, -0.05  # scale bar: 50 m/s^2
    ax0.plot([x0, x0 + 50 * scale], [y0, y0], color="k", linewidth=2)
    ax0.text(x0 + 25 * scale, y0 + 0.03, "50 m/s²", ha="center", fontsize=8)
    for ax in axes.flat:
        ax.set_xlim(*x_range)
        ax.set_ylim(*y_range)
        ax.grid(alpha=0.25)
    for ax in axes[1]:
        ax.set_xlabel("x (m)")
    for ax in axes[:, 0]:
        ax.set_ylabel("y (m)")
    handles, labels = axes[0, 1].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=8.5, frameon=False)
    fig.suptitle(
        "Fig. 3: end-effector held at (0.8, 0.5); accelerations drawn at "
        f"{scale * 1000:g} mm per m/s²",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0.07, 1, 0.97), h_pad=2.5)
    return fig


def figure4(sweep: dict, zoom: dict, *, marks, q1_range, best, zoom_width: float = 0.03):
    """Fig. 4: the largest leftward acceleration along the self-motion, with a zoom on its end.

    Parameters
    ----------
    sweep : dict
        ``q1``, ``static_accel``, ``moving_accel``, ``moving_margin`` arrays
        along the self-motion (m/s^2; NaN where the line misses).
    zoom : dict
        The same on a dense grid over the last ``zoom_width`` rad before the
        junction (``q1``, ``static_accel``, ``moving_accel``).
    marks : sequence of (q1, value, label)
        Configurations to point at (those of Fig. 3).
    q1_range : (float, float)
        The ends of the self-motion.
    best : (float, float)
        q1 and value of the moving optimum (marked in the zoom).

    Returns
    -------
    matplotlib figure
    """
    import matplotlib.pyplot as plt

    q1 = np.asarray(sweep["q1"])
    q1_min, q1_max = q1_range
    fig, ax = plt.subplots(figsize=(8, 4.6))
    plot_capability_sweep(
        q1,
        sweep["static_accel"],
        sweep["moving_accel"],
        ax,
        marks=marks,
        q1_range=q1_range,
        moving_blocked=np.asarray(sweep["moving_margin"]) < 0,
    )
    ax.set_xlim(q1_min - 0.03, q1_max + 0.03)
    top = 1.25 * best[1]
    moving = np.asarray(sweep["moving_accel"])
    low = float(np.nanmin(moving))
    ax.set_ylim(max(low, -0.1 * top) if low < 0 else 0.0, top)
    if low < -0.1 * top:  # say where the curve leaves the axes
        k = int(np.nanargmin(moving))
        ax.annotate(
            f"moving: down to {low:.0f} m/s²,\nthen the line misses",
            xy=(q1[k] + 0.004, -0.09 * top),
            xytext=(q1[k] + 0.04, 0.02 * top),
            fontsize=7,
            arrowprops={"arrowstyle": "->", "lw": 0.8},
        )
    ends = ((q1_min, "links 2-3 folded", "right"), (q1_max, "links 2-3 straight", "left"))
    for v, text, side in ends:
        ax.text(
            v,
            0.02,
            text,
            rotation=90,
            fontsize=7,
            ha=side,
            va="bottom",
            color="0.3",
            transform=ax.get_xaxis_transform(),
        )
    ax.legend(loc="upper left", bbox_to_anchor=(0.03, 1.0), fontsize=8, frameon=False)
    ax.set_title("Fig. 4: self-motion through q = [π/2, -π/2, -π/2], branch q3 < 0", fontsize=10)
    ins = ax.inset_axes([0.4, 0.47, 0.33, 0.42])
    ins.plot(zoom["q1"], zoom["static_accel"], color="0.6", linewidth=1.8)
    ins.plot(zoom["q1"], zoom["moving_accel"], color="k", linewidth=1.2)
    ins.axvline(q1_max, color="0.4", linestyle="--", linewidth=0.8)
    ins.plot(best[0], best[1], "v", color="k", markersize=5)
    ins.set_xlim(q1_max - zoom_width, q1_max + 0.002)
    ins.set_ylim(0, 1.1 * best[1])
    ins.tick_params(labelsize=7)
    ins.set_title(f"last {zoom_width:g} rad before the junction", fontsize=7)
    return fig


def figure6(tr, an, *, kick_t: float | None = None):
    """Figure 6: (a) r*, |x_grav|, |x_vel| and (b) potential, kinetic, total energy vs time.

    ``tr`` a :class:`~dynmanip.simulation.Trajectory`, ``an`` its
    :class:`~dynmanip.simulation.TrajectoryAnalysis`.  Line styles follow the
    paper: r* gray, |x_grav| light, |x_vel| heavy; potential light, kinetic
    heavy, total gray.  The actuator work is added dashed in (b); ``kick_t``
    is marked in (a).  Returns the figure.
    """
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(2, 1, figsize=(6.4, 6.4), sharex=True)
    a.plot(tr.t, an.radius, color="0.6", lw=1.5, label="$r^*$")
    a.plot(
        tr.t, np.linalg.norm(an.x_grav, axis=1), color="k", lw=0.8, label=r"$\|\ddot x_{grav}\|$"
    )
    a.plot(tr.t, np.linalg.norm(an.x_vel, axis=1), color="k", lw=2.2, label=r"$\|\ddot x_{vel}\|$")
    a.set_ylabel("acceleration, m/s$^2$")
    a.set_title("(a) acceleration radius and bias magnitudes", fontsize=10)
    if kick_t is not None:
        a.axvline(kick_t, color="0.75", lw=0.8, ls="--", zorder=0, label="kick (peak |x_vel|)")
    a.legend(frameon=False, fontsize=8)
    b.plot(tr.t, tr.potential - tr.potential[0], color="k", lw=0.8, label="potential")
    b.plot(tr.t, tr.kinetic, color="k", lw=2.2, label="kinetic")
    b.plot(tr.t, tr.total - tr.total[0], color="0.6", lw=1.5, label="total")
    b.plot(tr.t, tr.work, color="0.3", lw=0.8, ls="--", label="actuator work")
    b.set_ylabel("energy, J (relative to t = 0)")
    b.set_xlabel("time, s")
    b.set_title("(b) energy", fontsize=10)
    b.legend(frameon=False, fontsize=8)
    fig.tight_layout()
    return fig
