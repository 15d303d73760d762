"""Figures of the velocity-bias map: the bias set, the velocity manipulability picture,
the velocity-robust radius, and the assembled figures of ``dynmanip velocity`` and the
velocity-map study."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from .._validation import check_vector
from ..velocity_map import (
    VelocityAnalysis,
    VelocityBiasSet,
    VelocityRobustness,
    robust_polygon,
    x_vel_from_hessians,
)
from ..zonotope import zonotope
from ._primitives import (
    ACCELERATION_LABELS,
    WORKSPACE_LABELS,
    new_axes,
    plot_arm,
    plot_point,
    plot_polytope,
    plot_vector,
)

__all__ = [
    "bias_set_study_figure",
    "plot_bias_set_panel",
    "plot_robust_radius",
    "plot_velocity_bias_set",
    "plot_velocity_manipulability",
    "robust_radius_along_figure",
    "robust_radius_sweep_figure",
    "velocity_figure",
]

VELOCITY_SET_FACE = "#c0392b"
ROBUST_FACE = "0.55"


def plot_velocity_bias_set(
    bias_set: VelocityBiasSet,
    ax=None,
    *,
    origin: ArrayLike | None = None,
    scale: float = 1.0,
    facecolor: str = VELOCITY_SET_FACE,
    edgecolor: str = VELOCITY_SET_FACE,
    alpha: float = 0.35,
    label: str | None = None,
    zorder: float = 3,
):
    """Draw the velocity-bias set (filled region in 2-D, hull surface in 3-D).

    Parameters
    ----------
    bias_set : VelocityBiasSet
    ax : matplotlib axes, optional
    origin : (m,) array_like, optional
        Where a zero displacement is drawn (e.g. the stationary polytope's
        centre placed on the end-effector).
    scale : float
        Drawing units per m/s^2.

    Returns
    -------
    matplotlib axes
    """
    from matplotlib.patches import Polygon

    m = bias_set.dim
    if ax is None:
        ax = new_axes(m, labels=ACCELERATION_LABELS if origin is None and scale == 1.0
                      else WORKSPACE_LABELS)  # fmt: skip
    pts = bias_set.boundary * scale
    if origin is not None:
        pts = pts + check_vector("origin", origin, m)
    if m == 2:
        ax.add_patch(
            Polygon(
                pts,
                closed=True,
                facecolor=facecolor,
                edgecolor=edgecolor,
                alpha=alpha,
                label=label,
                zorder=zorder,
                linewidth=1.5,
            )
        )
        ax.update_datalim(pts)
        ax.autoscale_view()
        return ax
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    coll = Poly3DCollection(
        pts[bias_set.faces], facecolor=facecolor, edgecolor="none", alpha=alpha, label=label
    )
    ax.add_collection3d(coll)
    ax.auto_scale_xyz(pts[:, 0], pts[:, 1], pts[:, 2], had_data=True)
    return ax


def plot_velocity_manipulability(
    analysis: VelocityAnalysis,
    speed: float,
    ax=None,
    *,
    origin: ArrayLike | None = None,
    scale: float = 1.0,
    arm_points: ArrayLike | None = None,
    qd: ArrayLike | None = None,
    num: int = 720,
    set_alpha: float = 0.35,
):
    """The "velocity manipulability" picture at one configuration and speed.

    Draws, with zero acceleration at ``origin``: the stationary polytope
    (light grey); the set of places its centre can be moved to by any
    ``|qd| <= speed`` (``x_grav + speed^2 V``, red); for m = 2 also the
    velocity-robust polytope (accelerations available whatever the velocity,
    dark grey), the envelope of all polytopes (dashed) and the robust ball
    of radius r*(q, speed) (dotted circle).  Optionally the arm and the
    actual polytope at one ``qd``.

    Parameters
    ----------
    analysis : VelocityAnalysis
    speed : float
        Joint speed bound v (rad/s, or scaled units).
    ax : matplotlib axes, optional
    origin : (m,) array_like, optional
        Drawing position of zero acceleration (default: the end-effector
        position when ``arm_points`` is given, else the origin).
    scale : float
        Drawing units per m/s^2.
    arm_points : (k, m) array_like, optional
        Arm polyline to draw (``Robot.link_points(q)[:, axes]``).
    qd : (n,) array_like, optional
        Also draw the polytope at this joint velocity (outline) and its centre.
    num : int
        Resolution of the curved boundaries.
    set_alpha : float
        Opacity of the red set of reachable centres.

    Every element carries a legend label.

    Returns
    -------
    matplotlib axes
    """
    from matplotlib.patches import Circle, Polygon

    m = analysis.polytope.dim
    if ax is None:
        labels = WORKSPACE_LABELS if arm_points is not None or scale != 1.0 else None
        ax = new_axes(m, labels=labels or ACCELERATION_LABELS)
    if origin is None:
        origin = analysis.x if arm_points is not None else np.zeros(m)
    o = check_vector("origin", origin, m)
    P0 = analysis.polytope
    plot_polytope(
        P0,
        ax,
        origin=o,
        scale=scale,
        label="polytope at rest",
        zorder=1,
        alpha=1.0 if m == 2 else 0.2,
    )
    S = analysis.bias_set(speed, num=num)
    rob = analysis.robustness
    if m == 2:
        robust = robust_polygon(rob, speed)
        if len(robust) >= 3:
            ax.add_patch(
                Polygon(
                    o + scale * robust,
                    closed=True,
                    facecolor=ROBUST_FACE,
                    edgecolor="0.25",
                    label=f"robust polytope, |qd| <= {speed:.3g}",
                    zorder=2,
                )
            )
        # envelope P0 + speed^2 V: sum of support points, direction by direction
        vert = P0.center + np.sign(S.directions @ P0.generators) @ P0.generators.T
        env = o + scale * (vert + S.boundary)
        ax.plot(*np.vstack([env, env[:1]]).T, "--", color="0.3", lw=1.0, label="envelope")
        r = rob.radius(speed)
        if r > 0:
            ax.add_patch(
                Circle(
                    tuple(o), scale * r, fill=False, ls=":", color="k", lw=1.2, zorder=4,
                    label=f"robust ball: radius r*(q, {speed:.3g}) = {r:.3g} m/s²",
                )
            )  # fmt: skip
    set_size = float(np.ptp(S.boundary, axis=0).max()) if len(S.boundary) else 0.0
    tiny = set_size < 0.03 * float(np.ptp(P0.vertices, axis=0).max())
    plot_velocity_bias_set(
        S,
        ax,
        origin=o + scale * analysis.x_grav,
        scale=scale,
        alpha=set_alpha,
        label=f"centre reachable with |qd| <= {speed:.3g}"
        + (f" ({set_size:.2g} m/s² across: tiny here)" if tiny else ""),
    )
    if qd is not None and m == 2:
        qd = check_vector("qd", qd, analysis.H.shape[1])
        xv = x_vel_from_hessians(analysis.H, qd)
        Pq = zonotope(P0.generators, P0.center + xv)
        name = "[" + ", ".join(f"{v:g}" for v in qd) + "]"
        plot_polytope(
            Pq, ax, origin=o, scale=scale, facecolor="none", edgecolor="tab:blue", zorder=5,
            label=f"polytope at qd = {name}",
        )  # fmt: skip
        plot_point(
            o + scale * Pq.center, ax, facecolor="white", edgecolor="tab:blue", size=6,
            label=f"its centre (qd = {name})",
        )  # fmt: skip
    if arm_points is not None:  # on top, so the polytopes do not hide it
        plot_arm(np.asarray(arm_points, dtype=float)[:, :m], ax, zorder=4.5)
    plot_point(o, ax, facecolor="k", size=6, zorder=9, label="zero acceleration (end-effector)")
    plot_point(
        o + scale * analysis.x_grav, ax, facecolor="0.5", edgecolor="k", size=5,
        label="centre at rest (x_grav)",
    )  # fmt: skip
    return ax


def plot_robust_radius(
    robustness: VelocityRobustness,
    ax=None,
    *,
    max_speed: float | None = None,
    num: int = 400,
    label: str = "robust radius r*(q, v)",
    color: str = "k",
):
    """Plot r*(q, v) against v with the safe speed and the zero speed marked.

    Parameters
    ----------
    robustness : VelocityRobustness
    ax : matplotlib axes, optional
    max_speed : float, optional
        Right end of the speed axis (default: 1.25 x the zero speed, or 5 rad/s).
    num : int
        Number of speeds.

    Returns
    -------
    matplotlib axes
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(6, 4))
    rob = robustness
    if max_speed is None:
        vz = rob.zero_speed
        max_speed = 1.25 * vz if math.isfinite(vz) and vz > 0 else 5.0
    v = np.linspace(0.0, float(max_speed), int(num))
    ax.plot(v, rob.radius(v), color=color, lw=2, label=label)
    r0 = rob.stationary_radius
    ax.axhline(r0, color="0.6", lw=1, ls="--", label="stationary radius r*(q, 0)")
    ax.axhline(rob.fraction * r0, color="0.6", lw=0.8, ls=":")
    if math.isfinite(rob.safe_speed) and rob.safe_speed <= max_speed:
        ax.axvline(rob.safe_speed, color="tab:green", lw=1.2)
        ax.plot(
            [rob.safe_speed],
            [rob.fraction * r0],
            "o",
            color="tab:green",
            label=f"safe speed {rob.safe_speed:.3g} (r* = {rob.fraction:g} r*(q, 0))",
        )
    if math.isfinite(rob.zero_speed) and rob.zero_speed <= max_speed:
        ax.plot(
            [rob.zero_speed], [0.0], "s", color="tab:red", label=f"zero speed {rob.zero_speed:.3g}"
        )
    ax.set_xlabel("joint speed bound v = |qd| (rad/s)")
    ax.set_ylabel("acceleration radius (m/s$^2$)")
    ax.set_xlim(0.0, float(max_speed))
    ax.set_ylim(bottom=0.0)
    return ax


def plot_bias_set_panel(va: VelocityAnalysis, ax=None):
    """The unit-speed velocity-bias set with the tight-beta circle and its maximiser."""
    m = va.H.shape[0]
    ax = new_axes(m) if ax is None else ax
    b = va.map.beta
    plot_velocity_bias_set(va.bias_set(1.0), ax, label="{x_vel(qd) : |qd| <= 1}")
    x_star = b.beta * b.direction
    if m == 2:
        t = np.linspace(0, 2 * np.pi, 361)
        circle = b.beta * np.column_stack([np.cos(t), np.sin(t)])
        ax.plot(*circle.T, ":", color="k", lw=1, label=f"|x_vel| = beta = {b.beta:.4g}")
        plot_vector(np.zeros(2), x_star, ax, color="k")
    plot_point(np.zeros(m), ax, facecolor="k", size=5)
    plot_point(x_star, ax, facecolor="white", edgecolor="k", size=6, label="max |x_vel|")
    return ax


def velocity_figure(va: VelocityAnalysis, speed: float):
    """``dynmanip velocity --out``: (a) the polytope at rest and what ``|qd| <= speed``
    does to it, (b) the unit-speed velocity-bias set, (c) r*(q, v), in a 2 x 2 grid
    whose fourth cell holds the legend of (a) and (b).  Returns the figure."""
    import matplotlib.pyplot as plt

    m = va.H.shape[0]
    proj = "3d" if m == 3 else None
    unit = "rad/s" if va.qd_scale is None else "scaled units"
    fig = plt.figure(figsize=(11, 9.4))
    grid = fig.add_gridspec(
        2, 2, hspace=0.3, wspace=0.3, left=0.08, right=0.96, top=0.95, bottom=0.06
    )
    ax1 = fig.add_subplot(grid[0, 0], projection=proj)
    plot_velocity_manipulability(va, speed, ax1)
    ax1.set_title(f"(a) polytope at rest and what |qd| <= {speed:g} {unit} does to it", fontsize=10)
    ax2 = fig.add_subplot(grid[0, 1], projection=proj)
    plot_bias_set_panel(va, ax2)
    ax2.set_title("(b) velocity-bias set {x_vel : |qd| <= 1}", fontsize=10)
    per = "m/s$^2$ per (rad/s)$^2$" if va.qd_scale is None else "m/s$^2$ per unit$^2$"
    for ax, u in ((ax1, "m/s$^2$"), (ax2, per)):
        if m == 3:  # long labels collide in 3-D: the unit goes into the title
            ax.set_xlabel("x acceleration")
            ax.set_ylabel("y acceleration")
            ax.set_zlabel("z acceleration")
            ax.set_title(f"{ax.get_title()}\n(axes in {u})", fontsize=10)
            ax.set_box_aspect(None, zoom=0.9)
        else:
            ax.set_xlabel(f"x acceleration ({u})")
            ax.set_ylabel(f"y acceleration ({u})")
            ax.set_aspect("equal")
    ax3 = fig.add_subplot(grid[1, 0])
    plot_robust_radius(va.robustness, ax3)
    if va.qd_scale is not None:  # --qd-limits: speeds are |qd / qd_limits|, not rad/s
        ax3.set_xlabel("joint speed bound v = |qd / qd_limits| (scaled units)")
    ax3.axvline(speed, color="0.5", lw=0.8, ls="-.", label=f"|qd| = {speed:g} (panel a)")
    ax3.set_title(f"(c) velocity-robust acceleration radius, {va.robot}", fontsize=10)
    ax3.legend(fontsize=8.5, loc="lower left")
    handles = []
    for ax in (ax1, ax2):
        handles += list(zip(*ax.get_legend_handles_labels()))
    leg = fig.add_subplot(grid[1, 1])
    leg.axis("off")
    leg.legend(*zip(*handles), loc="center left", fontsize=9, frameon=False, title="(a), (b)")
    return fig


def bias_set_study_figure(va: VelocityAnalysis, arm_points, speed: float, paper_beta: float):
    """The velocity-map study's first figure, at case A's configuration.

    (a) The paper's Fig. 1 view at ``|qd| <= speed``, with a zoom on the set of
    places the polytope's centre can be moved to; (b) acceleration coordinates
    at the safe speed; (c) the unit-speed velocity-bias set with the tight beta
    and the paper's empirical beta.  One legend for all panels.  Returns the
    figure.
    """
    import matplotlib.pyplot as plt

    rob, b = va.robustness, va.map.beta
    n = va.H.shape[1]
    fig = plt.figure(figsize=(11, 8.6))
    grid = fig.add_gridspec(
        2, 2, width_ratios=[1.25, 1.0], height_ratios=[0.8, 1.0], hspace=0.25, wspace=0.22,
        left=0.07, right=0.98, top=0.95, bottom=0.05,
    )  # fmt: skip
    scale = 0.01

    ax = fig.add_subplot(grid[0, 0])
    ax.set_aspect("equal")
    plot_velocity_manipulability(
        va, speed, ax, arm_points=arm_points, scale=scale, qd=np.ones(n), num=360, set_alpha=0.8
    )
    ax.set_title(f"(a) at the end-effector, |qd| <= {speed:.3g} rad/s (= |[1, 1, 1]|)", fontsize=10)
    ax.set_xlabel(f"x (m); accelerations drawn at {scale:g} m per m/s$^2$")
    ax.set_ylabel("y (m)")
    ax.set_xlim(-0.08, 2.25)
    ax.set_ylim(-0.08, 1.1)
    # The reachable centres span a few m/s^2: a zoom around them, at 10x.
    S = va.bias_set(speed, num=360)
    c = va.x + scale * va.x_grav
    pts = np.vstack(
        [c + scale * S.boundary, [c], [c + scale * x_vel_from_hessians(va.H, np.ones(n))]]
    )
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    half = 0.65 * float(np.max(hi - lo))
    mid = 0.5 * (lo + hi)
    ins = ax.inset_axes([0.66, 0.30, 0.33, 0.56])
    plot_velocity_manipulability(
        va, speed, ins, arm_points=arm_points, scale=scale, qd=np.ones(n), num=360, set_alpha=0.8
    )
    ins.set_xlim(mid[0] - half, mid[0] + half)
    ins.set_ylim(mid[1] - half, mid[1] + half)
    ins.set_aspect("equal")
    ins.set_xticks([])
    ins.set_yticks([])
    ins.set_title(f"zoom: {2 * half / scale:.2g} m/s$^2$ across", fontsize=8)
    ax.indicate_inset_zoom(ins, edgecolor="0.3")

    ax2 = fig.add_subplot(grid[0, 1])
    ax2.set_aspect("equal")
    vs = rob.safe_speed
    plot_velocity_manipulability(va, vs, ax2, num=360, set_alpha=0.6)
    ax2.set_title(
        f"(b) at the safe speed |qd| <= {vs:.3g} rad/s:\nr*(q, v) = {rob.radius(vs):.3g} m/s$^2$"
        f" = {rob.fraction:g} r*(q, 0)",
        fontsize=10,
    )
    ax2.set_xlabel("x acceleration (m/s$^2$)")
    ax2.set_ylabel("y acceleration (m/s$^2$)")

    ax3 = fig.add_subplot(grid[1, 0])
    ax3.set_aspect("equal")
    plot_velocity_bias_set(va.bias_set(1.0), ax3, alpha=0.6, label="{x_vel(qd) : |qd| <= 1}")
    t = np.linspace(0, 2 * np.pi, 361)
    circle = np.column_stack([np.cos(t), np.sin(t)])
    ax3.plot(
        *(b.beta * circle).T, ":", color="k", lw=1.2, label=f"|x_vel| = tight beta = {b.beta:.4f}"
    )
    ax3.plot(*(paper_beta * circle).T, "--", color="0.5", lw=0.9,
             label=f"|x_vel| = {paper_beta:g} (the paper's beta)")  # fmt: skip
    x111 = x_vel_from_hessians(va.H, np.ones(n) / np.sqrt(n))
    plot_vector(np.zeros(2), b.beta * b.direction, ax3, color="k")
    plot_point(b.beta * b.direction, ax3, facecolor="white", label="largest |x_vel| (tight beta)")
    plot_point(x111, ax3, facecolor="tab:blue", edgecolor="tab:blue", size=5,
               label="x_vel at qd = [1, 1, 1] / sqrt(3)")  # fmt: skip
    plot_point(np.zeros(2), ax3, size=5)
    ax3.set_title("(c) velocity-bias set at unit speed |qd| = 1 rad/s", fontsize=10)
    ax3.set_xlabel("x acceleration (m/s$^2$ per (rad/s)$^2$)")
    ax3.set_ylabel("y acceleration (m/s$^2$ per (rad/s)$^2$)")

    # One legend: every label once, in the order first drawn.
    handles, seen = [], set()
    for a in (ax, ax2, ax3):
        for h, lab in zip(*a.get_legend_handles_labels()):
            key = lab.split(" <=")[0].split(": radius")[0]
            if key not in seen:
                seen.add(key)
                handles.append((h, _generic(lab)))
    leg = fig.add_subplot(grid[1, 1])
    leg.axis("off")
    leg.legend(*zip(*handles), loc="center left", fontsize=9, frameon=False,
               title="(a), (b), (c)", title_fontsize=9)  # fmt: skip
    return fig


def _generic(label: str) -> str:
    """A legend label without the speed of one panel (the shared legend spans two)."""
    for cut in (" with |qd| <= ", ", |qd| <= "):
        if cut in label:
            return label.split(cut)[0] + " with |qd| <= v"
    if label.startswith("robust ball"):
        return "robust ball: radius r*(q, v)"
    return label


def robust_radius_sweep_figure(va: VelocityAnalysis, sweep, speeds):
    """The velocity-robust radius (a priori) against the actual r* along a velocity ray.

    ``sweep`` is a :class:`~dynmanip.velocity_map.RobustnessAlongStates`;
    ``speeds`` the grid of the a priori curves.  Returns the figure.
    """
    import matplotlib.pyplot as plt

    rob = va.robustness
    fig, ax = plt.subplots(figsize=(8, 5))
    plot_robust_radius(
        rob, ax, max_speed=float(speeds[-1]), label="a priori: robust r*(q, v), any |qd| <= v"
    )
    ax.plot(speeds, rob.radius_at_speed(speeds), "k--", lw=0.8, label="a priori: any |qd| = v")
    actual = "a posteriori: actual r* along qd = w [1, 1, 1]"
    ax.plot(sweep.speed, sweep.actual_radius, "o", ms=3.5, color="tab:blue", label=actual)
    ax.set_title("Case A's configuration: robust radius vs the actual r* along the sweep")
    ax.set_ylim(0.0, 1.08 * max(float(sweep.actual_radius.max()), rob.stationary_radius))
    ax.legend(loc="lower left", fontsize=8)
    return fig


def robust_radius_along_figure(t, res):
    """The robust bound at the current speed against the actual r* along a trajectory.

    ``t`` (T,) times, ``res`` a :class:`~dynmanip.velocity_map.RobustnessAlongStates`.
    Returns the figure.
    """
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    ax1.plot(t, res.actual_radius, color="tab:blue", lw=1.6, label="a posteriori: actual r*")
    ax1.plot(t, res.robust_radius, color="k", lw=1.2, label="a priori: r*(q, |qd|), any |qd| <= v")
    ax1.plot(t, res.robust_radius_at_speed, color="k", lw=0.8, ls="--", label="a priori: |qd| = v")
    ax1.plot(t, res.stationary_radius, color="0.6", lw=0.8, label="at rest r*(q, 0)")
    ax1.set_ylabel("acceleration radius (m/s$^2$)")
    ax1.set_title("Case C's lift: the robust bound at the current speed vs the actual r*")
    ax1.set_ylim(0.0, 1.45 * float(np.nanmax(res.stationary_radius)))
    ax1.legend(fontsize=8, ncol=2, loc="upper center")
    ax2.plot(t, res.speed, color="tab:blue", lw=1.4, label="|qd|")
    safe = np.where(np.isfinite(res.safe_speed), res.safe_speed, np.nan)
    zero = np.where(np.isfinite(res.zero_speed), res.zero_speed, np.nan)
    ax2.plot(t, safe, color="tab:green", lw=1, label=f"safe speed ({res.fraction:g} r*)")
    ax2.plot(t, zero, color="tab:red", lw=1, label="zero speed")
    ax2.set_xlabel("t (s)")
    ax2.set_ylabel("joint speed (rad/s)")
    ax2.set_ylim(bottom=0.0)
    ax2.legend(fontsize=8)
    return fig
