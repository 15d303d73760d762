"""Case study B (Section III-B, Figs. 3 and 4): exploiting redundancy.

The planar three-link arm of Chiacchio holds its end-effector at (0.8, 0.5)
(the configuration of Fig. 1, q = [pi/2, -pi/2, -pi/2]) and reconfigures
along its self-motion.  Along it we look for the posture with the largest
leftward acceleration (d = [-1, 0]) twice: with the robot stationary
(polytope corrected for gravity) and with it moving (polytope corrected for
velocity and gravity), where "moving" is the self-motion itself -- joint 1 at
1 rad/s and joints 2 and 3 following the inverse kinematics given q1, i.e.
``qd = self_motion_velocity(J, drive=0, speed=1)``.

The sweep uses the closed-form self-motion (:func:`~dynmanip.redundancy.planar3_self_motion`)
on the start's elbow branch (q3 < 0), on an equally spaced q1 grid strictly
inside the interval where links 2 and 3 reach the end-effector, and refines
each optimum between its grid neighbours.  The report says how the optimum
depends on that grid, on the branch and on the curve's ends, where the
self-motion speed diverges.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..analysis import analyze
from ..redundancy import (
    Planar3SelfMotion,
    PostureOptimum,
    PostureSearch,
    planar3_self_motion,
    posture_search,
    refine_posture,
)
from ..report import Check, StudyResult, checks_table, save_figure, write_csv, write_json
from ..robot import chiacchio3

__all__ = [
    "Q0",
    "DIRECTION",
    "GRID_POINTS",
    "SENSITIVITY_POINTS",
    "compute",
    "plot_posture_panel",
    "plot_capability_sweep",
    "run",
]

Q0 = (np.pi / 2, -np.pi / 2, -np.pi / 2)
"""Start configuration (Fig. 1); the end-effector is at (0.8, 0.5)."""

DIRECTION = (-1.0, 0.0)
"""Leftward."""

DRIVE = 0
SPEED = 1.0
"""Joint 1 (index 0) drives the self-motion at 1 rad/s."""

GRID_POINTS = 1599
"""Interior q1 samples per branch: step (q1_max - q1_min) / 1600, about 0.7 mrad."""

SENSITIVITY_POINTS = (24, 49, 99, 199, 399, 799, 1599)
"""Coarser grids for the sensitivity table; ``N + 1`` divides 1600, so they nest in the
main grid and need no new evaluations."""

OTHER_BRANCH_POINTS = 799
"""Interior q1 samples on the other elbow branch (reported, not plotted), plus the
dense samples near the junction."""

ZOOM_WIDTH = 0.03
ZOOM_POINTS = 400
"""A dense sweep over the last ZOOM_WIDTH rad of q1 before the junction (Fig. 4 inset)."""

PAPER_MOVING_Q = (2.02, -2.34, 0.00)
LITTLE_DIFFERENCE = 0.10
"""'Little difference': moving within 10 % of stationary."""

SCALE = 0.005
"""Drawing scale of accelerations in Fig. 3: m per m/s^2 (1 m drawn = 200 m/s^2)."""


# ---------------------------------------------------------------------------
# Computation
# ---------------------------------------------------------------------------


def _q1_index(search: PostureSearch) -> np.ndarray:
    return search.q[:, 0]


def _pattern(active: np.ndarray) -> str:
    return "".join({1: "+", -1: "-", 0: "0"}[int(v)] for v in active)


def _extrema(values: np.ndarray, active: np.ndarray) -> list[dict]:
    """Local extrema of a sampled curve and whether the exit constraint changes there."""
    out = []
    pats = [_pattern(a) for a in active]
    for i in range(1, len(values) - 1):
        w = values[i - 1 : i + 2]
        if not np.all(np.isfinite(w)):
            continue
        if w[1] > w[0] and w[1] > w[2]:
            kind = "max"
        elif w[1] < w[0] and w[1] < w[2]:
            kind = "min"
        else:
            continue
        change = pats[i - 1] != pats[i] or pats[i] != pats[i + 1]
        out.append({"index": i, "kind": kind, "value": float(w[1]), "vertex_change": change})
    return out


def _changes(values: np.ndarray, active: np.ndarray) -> list[int]:
    """Sample indices i where the exit constraint differs between i - 1 and i."""
    pats = [_pattern(a) for a in active]
    return [
        i
        for i in range(1, len(pats))
        if pats[i] != pats[i - 1] and np.isfinite(values[i]) and np.isfinite(values[i - 1])
    ]


def _sensitivity(robot, search: PostureSearch, d) -> list[dict]:
    rows = []
    fine = search.q.shape[0] + 1
    q1 = _q1_index(search)
    for n in SENSITIVITY_POINTS:
        stride = fine // (n + 1)
        idx = stride * np.arange(1, n + 1) - 1
        row: dict = {"points": n, "step": float((q1[1] - q1[0]) * stride)}
        for cond, vals in (("static", search.static_accel), ("moving", search.moving_accel)):
            sub = vals[idx]
            k = int(np.nanargmax(sub))
            row[f"{cond}_grid_q1"] = float(q1[idx[k]])
            row[f"{cond}_grid_accel"] = float(sub[k])
            opt = refine_posture(
                robot, search.q[idx], k, d, condition=cond, drive=DRIVE, speed=SPEED, x=search.x
            )
            row[f"{cond}_refined_q1"] = float(opt.q[0])
            row[f"{cond}_refined_accel"] = float(opt.accel)
        row["grid_ratio"] = row["moving_grid_accel"] / row["static_grid_accel"]
        row["refined_ratio"] = row["moving_refined_accel"] / row["static_refined_accel"]
        rows.append(row)
    return rows


def _little_difference(sm: Planar3SelfMotion, search: PostureSearch) -> dict:
    """The stretch of q1 around the start where moving is within 10 % of stationary."""
    q1 = _q1_index(search)
    st, mv = search.static_accel, search.moving_accel
    rel = np.abs(mv - st) / st
    ok = np.isfinite(rel) & (rel <= LITTLE_DIFFERENCE)
    k0 = int(np.argmin(np.abs(q1 - sm.q0[0])))
    if not ok[k0]:
        return {"holds_at_start": False}
    lo = k0
    while lo > 0 and ok[lo - 1]:
        lo -= 1
    hi = k0
    while hi < len(q1) - 1 and ok[hi + 1]:
        hi += 1
    return {
        "holds_at_start": True,
        "q1_from": float(q1[lo]),
        "q1_to": float(q1[hi]),
        "distance_to_junction": float(sm.q1_max - q1[hi]),
        "distance_to_folded_end": float(q1[lo] - sm.q1_min),
        "max_relative_difference_inside": float(np.nanmax(rel[lo : hi + 1])),
        "relative_difference_near_junction": float(
            np.nanmax(rel[hi + 1 :]) if hi + 1 < len(rel) else np.nan
        ),
    }


def _optimum_dict(o: PostureOptimum) -> dict:
    return {
        "q": o.q.tolist(),
        "qd": o.qd.tolist(),
        "accel": o.accel,
        "accel_other": o.accel_other,
        "margin": o.margin,
        "active": _pattern(o.active),
        "grid_accel": o.grid_accel,
        "refined": o.refined,
    }


def compute(grid_points: int = GRID_POINTS) -> dict:
    """Everything case B reports, without writing files.

    Parameters
    ----------
    grid_points : int
        Interior q1 samples per branch; ``grid_points + 1`` must be a multiple
        of 1600 for the sensitivity table (the default is 1599).

    Returns
    -------
    dict
        ``robot``, ``self_motion`` (Planar3SelfMotion), ``search`` and
        ``other_search`` (PostureSearch on the start's and the other branch),
        ``zoom`` (PostureSearch on a dense grid just before the junction),
        ``sensitivity`` (rows), ``extrema``, ``little_difference``,
        ``sustainable`` and ``peak`` (the region where moving beats twice the
        static optimum).
    """
    robot = chiacchio3()
    d = np.array(DIRECTION)
    sm = planar3_self_motion(robot.lengths, Q0)
    q1 = sm.grid(grid_points)
    search = posture_search(
        robot, sm.configurations(q1), d, drive=DRIVE, speed=SPEED, x=sm.x, refine=True
    )
    q1_zoom = np.linspace(sm.q1_max - ZOOM_WIDTH, sm.q1_max - 1e-6, ZOOM_POINTS)
    # The other branch: a coarser grid, dense near the junction (its peak is there too).
    q1_other = sm.grid(OTHER_BRANCH_POINTS)
    q1_other = np.concatenate([q1_other[q1_other < q1_zoom[0]], q1_zoom])
    other = posture_search(
        robot,
        sm.configurations(q1_other, -sm.elbow),
        d,
        drive=DRIVE,
        speed=SPEED,
        x=sm.x,
        refine=True,
    )
    zoom = posture_search(
        robot, sm.configurations(q1_zoom), d, drive=DRIVE, speed=SPEED, x=sm.x, refine=False
    )
    # Extrema and constraint changes along the curve of Fig. 4: the main grid with its
    # last ZOOM_WIDTH rad replaced by the dense sweep.
    keep = q1 < q1_zoom[0]
    q1_fig = np.concatenate([q1[keep], q1_zoom])
    extrema = {}
    for cond in ("static", "moving"):
        vals = np.concatenate(
            [getattr(search, f"{cond}_accel")[keep], getattr(zoom, f"{cond}_accel")]
        )
        act = np.vstack([getattr(search, f"{cond}_active")[keep], getattr(zoom, f"{cond}_active")])
        ext = _extrema(vals, act)
        chg = _changes(vals, act)
        ext_idx = {e["index"] for e in ext}
        extrema[cond] = {
            "extrema": [{**e, "q1": float(q1_fig[e["index"]])} for e in ext],
            "changes": [
                {
                    "q1": float(0.5 * (q1_fig[i - 1] + q1_fig[i])),
                    "from": _pattern(act[i - 1]),
                    "to": _pattern(act[i]),
                    "at_extremum": bool({i - 1, i} & ext_idx),
                }
                for i in chg
            ],
        }
    mv, st = search.moving_accel, search.static_accel
    sustain = np.where(search.moving_margin >= 0, mv, np.nan)
    ks = int(np.nanargmax(sustain))
    k0 = int(np.argmin(np.abs(q1 - sm.q0[0])))
    blocked = k0 + np.flatnonzero(search.moving_margin[k0:] < 0)  # first one past the start
    # Where moving beats twice the static optimum, on the dense grid near the junction.
    twice = np.flatnonzero(zoom.moving_accel > 2.0 * search.static_best.accel)
    zq1 = zoom.q[:, 0]
    peak = {
        "q1_from": float(zq1[twice[0]]) if twice.size else None,
        "q1_to": float(zq1[twice[-1]]) if twice.size else None,
        "width": float(zq1[twice[-1]] - zq1[twice[0]] + (zq1[1] - zq1[0])) if twice.size else 0.0,
        "zoom_step": float(zq1[1] - zq1[0]),
    }
    miss = np.flatnonzero(~np.isfinite(mv))
    return {
        "robot": robot,
        "direction": d,
        "self_motion": sm,
        "search": search,
        "other_search": other,
        "zoom": zoom,
        "sensitivity": _sensitivity(robot, search, d),
        "extrema": extrema,
        "little_difference": _little_difference(sm, search),
        "sustainable": {
            "q": search.q[ks].tolist(),
            "accel": float(sustain[ks]),
            "static_best_ratio": float(sustain[ks] / search.static_best.accel),
            "blocked_from_q1": float(q1[blocked[0]]) if blocked.size else None,
        },
        "peak": peak,
        "moving_misses": {
            "samples": int(miss.size),
            "near_junction_from_q1": float(q1[miss[miss > len(q1) // 2][0]])
            if np.any(miss > len(q1) // 2)
            else None,
            "near_folded_end_to_q1": float(q1[miss[miss < len(q1) // 2][-1]])
            if np.any(miss < len(q1) // 2)
            else None,
        },
        "max_static_difference": float(np.nanmax(np.abs(mv - st))),
    }


# ---------------------------------------------------------------------------
# Figures
# ---------------------------------------------------------------------------


def plot_posture_panel(
    robot,
    q,
    qd=None,
    ax=None,
    *,
    direction=DIRECTION,
    scale: float = SCALE,
    title: str | None = None,
):
    """One panel of Fig. 3: the arm, its acceleration polytope and ellipsoids, and the
    largest acceleration along ``direction`` as a line from the end-effector.

    Accelerations are drawn at ``x + scale * a`` with ``x`` the end-effector.
    With ``qd`` None the robot is at rest: the polytope and the (white)
    ellipsoid are corrected for gravity.  With ``qd`` they are corrected for
    velocity and gravity, and the gravity-only ellipsoid is superimposed in
    dark grey, as in the paper's Fig. 1.

    Parameters
    ----------
    robot : Robot
        A planar arm.
    q, qd : (n,) array_like
    ax : matplotlib axes, optional
    direction : (2,) array_like
    scale : float
        m of drawing per m/s^2.
    title : str, optional

    Returns
    -------
    matplotlib axes
    """
    from ..plotting import (
        ELLIPSOID_GRAVITY_FACE,
        new_axes,
        plot_arm,
        plot_ellipsoid,
        plot_point,
        plot_polytope,
    )

    ax = new_axes(2) if ax is None else ax
    a = analyze(robot, q, qd, direction=direction)
    x = a.terms.x
    moving = qd is not None and np.any(np.asarray(qd) != 0)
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
    pts = robot.link_points(q)[:, :2]
    plot_arm(pts, ax, zorder=0.5)  # under the (translucent) polytope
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
    plot_point(a.polytope.centroid * scale + x, ax, facecolor="white", size=6)
    if moving:
        plot_point(
            a.ellipsoid_gravity_only.center * scale + x, ax, facecolor="0.6", edgecolor="k", size=6
        )
    plot_point(x, ax, facecolor="k", size=6)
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


def _figure3(data: dict, out_dir: Path) -> list[Path]:
    import matplotlib.pyplot as plt

    robot, s = data["robot"], data["search"]
    sb, mb = s.static_best, s.moving_best
    panels = [
        ("a", "best static posture, stationary", sb.q, None),
        ("b", "best static posture, moving", sb.q, sb.qd),
        ("c", "best moving posture, stationary", mb.q, None),
        ("d", "best moving posture, moving", mb.q, mb.qd),
    ]
    fig, axes = plt.subplots(2, 2, figsize=(10, 7.2), sharex=True, sharey=True)
    rows: dict[str, list] = {k: [] for k in ("panel", "item", "index", "x", "y", "unit")}

    def add(panel, item, pts, unit):
        for i, p in enumerate(np.atleast_2d(pts)):
            rows["panel"].append(panel)
            rows["item"].append(item)
            rows["index"].append(i)
            rows["x"].append(float(p[0]))
            rows["y"].append(float(p[1]))
            rows["unit"].append(unit)

    for ax, (key, label, q, qd) in zip(axes.flat, panels):
        a = analyze(robot, q, qd, direction=DIRECTION)
        t = a.directional.max
        value = "line misses" if t is None else f"{t:.1f} m/s²"
        title = f"({key}) {label}: {value}\nq = [{q[0]:.3f}, {q[1]:.3f}, {q[2]:.3f}]"
        plot_posture_panel(robot, q, qd, ax, title=title)
        add(key, "arm_point", robot.link_points(q)[:, :2], "m")
        add(key, "polytope_vertex", a.polytope.vertices, "m/s^2")
        add(key, "ellipsoid_boundary", a.ellipsoid.boundary(120), "m/s^2")
        if qd is not None:
            add(key, "gravity_ellipsoid_boundary", a.ellipsoid_gravity_only.boundary(120), "m/s^2")
        add(key, "x_bias", a.x_bias, "m/s^2")
        if t is not None:
            add(key, "leftward_line", np.array([[0.0, 0.0], t * a.directional.direction]), "m/s^2")
    ax0 = axes[1, 0]
    # Scale bar: 50 m/s^2.
    x0, y0 = 1.0, -0.05
    ax0.plot([x0, x0 + 50 * SCALE], [y0, y0], color="k", linewidth=2)
    ax0.text(x0 + 25 * SCALE, y0 + 0.03, "50 m/s²", ha="center", fontsize=8)
    for ax in axes.flat:
        ax.set_xlim(-0.6, 1.45)
        ax.set_ylim(-0.12, 1.22)
        ax.grid(alpha=0.25)
    for ax in axes[1]:
        ax.set_xlabel("x (m)")
    for ax in axes[:, 0]:
        ax.set_ylabel("y (m)")
    handles, labels = axes[0, 1].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=8, frameon=False)
    fig.suptitle(
        "Fig. 3: end-effector held at (0.8, 0.5); accelerations drawn at "
        f"{SCALE * 1000:g} mm per m/s²",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0.04, 1, 0.97), h_pad=2.5)
    stem = out_dir / "figure3"
    files = save_figure(fig, stem)
    files.append(write_csv(stem.with_suffix(".csv"), rows))
    return files


def _columns(s: PostureSearch, grid: str) -> dict:
    return {
        "q1": s.q[:, 0],
        "q2": s.q[:, 1],
        "q3": s.q[:, 2],
        "qd2": s.qd[:, 1],
        "qd3": s.qd[:, 2],
        "static_accel": s.static_accel,
        "moving_accel": s.moving_accel,
        "static_active": np.array([_pattern(a) for a in s.static_active]),
        "moving_active": np.array([_pattern(a) for a in s.moving_active]),
        "static_margin": s.static_margin,
        "moving_margin": s.moving_margin,
        "grid": np.full(len(s.q), grid),
    }


def _figure4(data: dict, out_dir: Path) -> list[Path]:
    import matplotlib.pyplot as plt

    sm, s, o, z = data["self_motion"], data["search"], data["other_search"], data["zoom"]
    sb, mb = s.static_best, s.moving_best
    # The main grid, with its last ZOOM_WIDTH rad replaced by the dense sweep.
    main, dense = _columns(s, "main"), _columns(z, "dense")
    keep = main["q1"] < dense["q1"][0]
    cols = {k: np.concatenate([main[k][keep], dense[k]]) for k in main}
    q1 = cols["q1"]
    fig, ax = plt.subplots(figsize=(8, 4.6))
    marks = [
        (sb.q[0], sb.accel, "(a, b)"),
        (mb.q[0], mb.accel, "(c, d)"),
    ]
    plot_capability_sweep(
        q1,
        cols["static_accel"],
        cols["moving_accel"],
        ax,
        marks=marks,
        q1_range=(sm.q1_min, sm.q1_max),
        moving_blocked=cols["moving_margin"] < 0,
    )
    ax.set_xlim(sm.q1_min - 0.03, sm.q1_max + 0.03)
    top = 1.25 * mb.accel
    low = float(np.nanmin(cols["moving_accel"]))
    ax.set_ylim(max(low, -0.1 * top) if low < 0 else 0.0, top)
    if low < -0.1 * top:  # say where the curve leaves the axes
        k = int(np.nanargmin(cols["moving_accel"]))
        ax.annotate(
            f"moving: down to {low:.0f} m/s²,\nthen the line misses",
            xy=(q1[k] + 0.004, -0.09 * top),
            xytext=(q1[k] + 0.04, 0.02 * top),
            fontsize=7,
            arrowprops={"arrowstyle": "->", "lw": 0.8},
        )
    for v, text, side in (
        (sm.q1_min, "links 2-3 folded", "right"),
        (sm.q1_max, "links 2-3 straight", "left"),
    ):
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
    # Zoom on the end of the curve where the self-motion speed diverges.
    ins = ax.inset_axes([0.4, 0.47, 0.33, 0.42])
    zq1 = z.q[:, 0]
    ins.plot(zq1, z.static_accel, color="0.6", linewidth=1.8)
    ins.plot(zq1, z.moving_accel, color="k", linewidth=1.2)
    ins.axvline(sm.q1_max, color="0.4", linestyle="--", linewidth=0.8)
    ins.plot(mb.q[0], mb.accel, "v", color="k", markersize=5)
    ins.set_xlim(sm.q1_max - ZOOM_WIDTH, sm.q1_max + 0.002)
    ins.set_ylim(0, 1.1 * mb.accel)
    ins.tick_params(labelsize=7)
    ins.set_title(f"last {ZOOM_WIDTH:g} rad before the junction", fontsize=7)
    stem = out_dir / "figure4"
    files = save_figure(fig, stem)
    files.append(write_csv(stem.with_suffix(".csv"), cols))
    files.append(write_csv(out_dir / "other_branch.csv", _columns(o, "main")))
    return files


# ---------------------------------------------------------------------------
# Report
# ---------------------------------------------------------------------------


def _vec(v, digits: int = 3) -> str:
    return "[" + ", ".join(f"{float(a):.{digits}f}" for a in v) + "]"


def _checks(data: dict) -> list[Check]:
    sm, s = data["self_motion"], data["search"]
    sb, mb = s.static_best, s.moving_best
    junction = sm.end_configurations()[1]
    near = abs(mb.q[0] - PAPER_MOVING_Q[0]) <= 0.01 and abs(mb.q[2]) <= 0.15
    ld = data["little_difference"]
    ld_ok = bool(ld.get("holds_at_start")) and ld["distance_to_junction"] <= 0.2
    checks = [
        Check(
            "moving optimum near q = [2.02, -2.34, 0.00], distal links aligned",
            _vec(PAPER_MOVING_Q, 2),
            _vec(mb.q),
            "q1 within 0.01 rad; abs(q3) <= 0.15 rad (links 2-3 within 9 deg of aligned)",
            bool(near),
            f"The paper's configuration is the junction of the two branches at the end of "
            f"the q1 interval, {_vec(junction, 4)} (q3 = 0), where the self-motion speed "
            f"diverges; our maximum lies {sm.q1_max - mb.q[0]:.4f} rad of q1 before it, "
            f"with |qd| = {np.linalg.norm(mb.qd):.1f} rad/s.",
        ),
        Check(
            "more than twofold improvement (moving optimum / static optimum)",
            "> 2",
            f"{s.ratio:.2f} ({mb.accel:.1f} / {sb.accel:.1f} m/s²)",
            "> 2",
            bool(s.ratio > 2.0),
            "Only on a fine grid: see the sensitivity table.",
        ),
        Check(
            "velocity makes little difference until near that configuration",
            "little difference until the arm approaches it",
            (
                f"within {LITTLE_DIFFERENCE:.0%} for q1 in [{ld['q1_from']:.3f}, "
                f"{ld['q1_to']:.3f}], up to {ld['distance_to_junction']:.3f} rad before the "
                "junction"
            )
            if ld.get("holds_at_start")
            else "not even at the start",
            f"moving within {LITTLE_DIFFERENCE:.0%} of static from the start to within "
            "0.2 rad of the junction",
            ld_ok,
            (
                f"Towards the other end of the interval (links 2-3 folded, where the "
                f"self-motion speed also diverges) velocity matters again below q1 = "
                f"{ld['q1_from']:.3f}; the paper does not discuss that end."
            )
            if ld.get("holds_at_start")
            else "",
        ),
    ]
    for cond in ("static", "moving"):
        ex = data["extrema"][cond]
        maxima = [e for e in ex["extrema"] if e["kind"] == "max"]
        minima = [e for e in ex["extrema"] if e["kind"] == "min"]
        chg = ex["changes"]
        at_ext = sum(c["at_extremum"] for c in chg)
        max_at = sum(e["vertex_change"] for e in maxima)
        min_at = sum(e["vertex_change"] for e in minima)
        checks.append(
            Check(
                f"{cond}: local extrema where the active torque constraint changes at a vertex",
                "extrema occur whenever the active constraint changes",
                f"{at_ext}/{len(chg)} changes are local extrema; maxima at a change "
                f"{max_at}/{len(maxima)}, minima {min_at}/{len(minima)}",
                "every change of the exit facet (within one grid step) is a local extremum",
                bool(chg) and at_ext == len(chg),
                "The changes give kinks that are local maxima (the capability is a minimum "
                "over facets, so its kinks point up); the local minima lie inside one facet, "
                "where the capability is smooth.",
            )
        )
    rel_b = abs(sb.accel_other - sb.accel) / sb.accel
    checks += [
        Check(
            "Fig. 3b: velocity has little effect at the best static posture",
            "small offset between ellipsoids",
            f"moving {sb.accel_other:.1f} vs stationary {sb.accel:.1f} m/s² ({rel_b:.1%})",
            f"within {LITTLE_DIFFERENCE:.0%}",
            bool(rel_b <= LITTLE_DIFFERENCE),
        ),
        Check(
            "stationary: (a) preferred to (c)",
            "(a) > (c)",
            f"{sb.accel:.1f} > {mb.accel_other:.1f} m/s²",
            "strict",
            bool(sb.accel > mb.accel_other),
        ),
        Check(
            "moving: (d) preferred to (b)",
            "(d) > (b)",
            f"{mb.accel:.1f} > {sb.accel_other:.1f} m/s²",
            "strict",
            bool(mb.accel > sb.accel_other),
        ),
    ]
    return checks


def _sensitivity_table(rows: list[dict]) -> str:
    lines = [
        "| grid points | step (mrad) | static best (grid) | moving best (grid) | ratio (grid) "
        "| static (refined) | moving (refined) | ratio (refined) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['points']} | {1000 * r['step']:.2f} "
            f"| {r['static_grid_accel']:.1f} at {r['static_grid_q1']:.4f} "
            f"| {r['moving_grid_accel']:.1f} at {r['moving_grid_q1']:.4f} "
            f"| {r['grid_ratio']:.2f} "
            f"| {r['static_refined_accel']:.1f} at {r['static_refined_q1']:.4f} "
            f"| {r['moving_refined_accel']:.1f} at {r['moving_refined_q1']:.4f} "
            f"| {r['refined_ratio']:.2f} |"
        )
    return "\n".join(lines)


def _report(data: dict, checks: list[Check], prefix: str = "") -> str:
    """The Markdown section; figure links are ``prefix + "figure3.png"``."""
    sm, s, o = data["self_motion"], data["search"], data["other_search"]
    sb, mb = s.static_best, s.moving_best
    osb, omb = o.static_best, o.moving_best
    h = s.q[1, 0] - s.q[0, 0]
    peak, sus, miss = data["peak"], data["sustainable"], data["moving_misses"]
    junction = sm.end_configurations()[1]
    folded = sm.end_configurations()[0]
    ext = data["extrema"]
    smax = sorted(
        (e for e in ext["static"]["extrema"] if e["kind"] == "max"), key=lambda e: -e["value"]
    )[:2]
    folded_note = " (links 2-3 nearly folded)" if abs(osb.q[2]) > 2.8 else ""
    nxt = omb.index + 1
    cliff = nxt < len(o.q) and not np.isfinite(o.moving_accel[nxt])
    cliff_note = (
        ", right where the leftward line leaves the polytope (the next sample misses it)"
        if cliff
        else ""
    )
    top_static = " and ".join(f"{e['value']:.1f} m/s² at q1 = {e['q1']:.3f}" for e in smax)
    chg_lines = []
    for cond in ("static", "moving"):
        items = ", ".join(f"{c['q1']:.4f} ({c['from']} → {c['to']})" for c in ext[cond]["changes"])
        chg_lines.append(f"  - {cond}: {items}")
    return f"""## Case study B: exploiting redundancy (Section III-B, Figs. 3 and 4)

The arm of Fig. 1 holds its end-effector at ({sm.x[0]:.1f}, {sm.x[1]:.1f}) and moves
along its self-motion; we look for the posture with the largest leftward acceleration,
d = [-1, 0], stationary (polytope corrected for gravity) and moving (corrected for
velocity and gravity).  "Moving" is the self-motion itself, as the paper describes it:
joint 1 at 1 rad/s and joints 2 and 3 "in accordance with the inverse kinematics
solution given q1", i.e. q̇ with J q̇ = 0 and q̇1 = 1 (`self_motion_velocity`).

![Figure 3]({prefix}figure3.png)

![Figure 4]({prefix}figure4.png)

### Results

| | q (rad) | stationary (m/s²) | moving (m/s²) |
|---|---|---|---|
| best static posture, Fig. 3a/b | {_vec(sb.q)} | **{sb.accel:.1f}** | {sb.accel_other:.1f} |
| best moving posture, Fig. 3c/d | {_vec(mb.q)} | {mb.accel_other:.1f} | **{mb.accel:.1f}** |

Moving optimum / static optimum = **{s.ratio:.2f}**.  At the best moving posture the
self-motion velocity is q̇ = {_vec(mb.qd, 2)} rad/s and x_vel =
{_vec(analyze(data["robot"], mb.q, mb.qd).x_vel, 1)} m/s²: the velocity bias, not the
shape of the polytope, produces the improvement.

{checks_table(checks)}

### How the search was done

- **Self-motion**: closed form (`planar3_self_motion`).  With the end-effector at
  (0.8, 0.5) joint 1 can move over q1 ∈ [{sm.q1_min:.4f}, {sm.q1_max:.4f}] rad; at
  q1_min links 2 and 3 are folded ({_vec(folded, 4)}), at q1_max they are straight
  ({_vec(junction, 4)}, the paper's configuration).  At both ends the two elbow
  branches (q3 < 0 and q3 > 0) meet, so the self-motion is one closed loop.  The
  numerical continuation (`trace_self_motion`) traces the same loop; the tests check
  that the two agree.
- **Branch**: the start's, q3 < 0 (Fig. 1 has q3 = -π/2), as a function of q1 as in
  Fig. 4.
- **Grid**: {len(s.q)} equally spaced q1 values strictly inside the interval (step
  {1000 * h:.3f} mrad); each optimum is then refined between its grid neighbours
  (points on the chords, projected back onto the end-effector position).
- **Ends of the curve**: the self-motion speed diverges at both ends (q̇1/ds = 0 there,
  so q̇2, q̇3 ∝ (q1_max − q1)^(-1/2) with q̇1 = 1), and x_vel ∝ |q̇|² with it.  The ends
  themselves are excluded.  Moving toward the straight end, x_vel grows leftward and
  upward: the leftward capability climbs steeply to its peak and then the horizontal line
  through the end-effector misses the translated polytope altogether (from q1 =
  {miss["near_junction_from_q1"]:.4f}, {sm.q1_max - miss["near_junction_from_q1"]:.4f}
  rad before the junction; gaps in Fig. 4).  Near the folded end the line misses too (up
  to q1 = {miss["near_folded_end_to_q1"]:.4f}).
- **Active constraints**: at each sample we record which torques are saturated where
  the leftward line leaves the polytope (`exit_saturation`; +/-/0 per joint in the CSV).
  Changes along the branch:
{chr(10).join(chg_lines)}

### Sensitivity to the resolution

The moving optimum sits on a narrow peak: moving capability exceeds twice the static
optimum only for q1 in [{peak["q1_from"]:.4f}, {peak["q1_to"]:.4f}], a width of about
{1000 * peak["width"]:.1f} mrad ({peak["width"] / (sm.q1_max - sm.q1_min):.2%} of the
interval).  A grid coarser than that can miss it, and refining from the best sample of a
coarse grid cannot recover a peak the grid never sampled.  Coarser grids nested in ours:

{_sensitivity_table(data["sensitivity"])}

The static optimum is robust: its two highest local maxima, {top_static}, are kinks that
refinement resolves from any of these grids.  The moving optimum, and hence the ratio,
depends on the resolution near the junction.  The paper's "more than twofold" needs a grid of step
below about {1000 * peak["width"]:.1f} mrad or, as here, refinement of a fine one.

### Beyond the paper

- **The other branch** (q3 > 0) gives a higher static optimum,
  {osb.accel:.1f} m/s² at {_vec(osb.q)}{folded_note}, and a higher moving
  peak, {omb.accel:.1f} m/s² at {_vec(omb.q)} (ratio {o.ratio:.2f}){cliff_note}.  The twofold
  improvement therefore holds on either branch, but the numbers depend on the branch.
- **Can the arm sustain the moving optimum?** At the best moving posture zero
  acceleration lies outside the moving polytope (signed margin {mb.margin:.1f} m/s²):
  no admissible torque keeps the end-effector still at that speed, so the self-motion
  with q̇1 = 1 rad/s cannot actually be followed there (shaded in Fig. 4).  Requiring
  that the arm can hold the end-effector still, the best moving posture is
  {_vec(sus["q"])} with {sus["accel"]:.1f} m/s², only {sus["static_best_ratio"]:.2f}× the
  static optimum.  The paper's "(nearly) complete" reconfiguration may allude to this.
"""


def run(out_dir: Path) -> StudyResult:
    """Reproduce case study B into ``out_dir``: Figures 3 and 4, CSVs, summary.json.

    Returns
    -------
    StudyResult
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    data = compute()
    s, o = data["search"], data["other_search"]
    sm = data["self_motion"]
    files = _figure3(data, out_dir) + _figure4(data, out_dir)
    checks = _checks(data)
    summary = {
        "static_best_q": s.static_best.q,
        "static_best_accel": s.static_best.accel,
        "moving_best_q": s.moving_best.q,
        "moving_best_accel": s.moving_best.accel,
        "moving_at_static_best": s.static_best.accel_other,
        "static_at_moving_best": s.moving_best.accel_other,
        "ratio": s.ratio,
        "static_best": _optimum_dict(s.static_best),
        "moving_best": _optimum_dict(s.moving_best),
        "paper_moving_q": PAPER_MOVING_Q,
        "direction": DIRECTION,
        "drive_joint": DRIVE + 1,
        "speed": SPEED,
        "start_q": Q0,
        "x": sm.x,
        "branch": "q3 < 0 (the start's)",
        "q1_range": [sm.q1_min, sm.q1_max],
        "q1_ends": sm.ends,
        "junction_q": sm.end_configurations()[1],
        "folded_q": sm.end_configurations()[0],
        "grid_points": len(s.q),
        "grid_step": float(s.q[1, 0] - s.q[0, 0]),
        "sensitivity": data["sensitivity"],
        "peak_over_twice_static": data["peak"],
        "little_difference": data["little_difference"],
        "extrema": data["extrema"],
        "moving_misses": data["moving_misses"],
        "sustainable_moving_best": data["sustainable"],
        "other_branch": {
            "static_best": _optimum_dict(o.static_best),
            "moving_best": _optimum_dict(o.moving_best),
            "ratio": o.ratio,
        },
        "checks": checks,
    }
    files.append(write_json(out_dir / "summary.json", summary))
    # The section goes into OUT/report.md, one folder up; the copy here links locally.
    report = _report(data, checks, prefix=f"{out_dir.name}/")
    (out_dir / "report.md").write_text(_report(data, checks))
    files.append(out_dir / "report.md")
    return StudyResult(
        name="case-b",
        title="Case study B: exploiting redundancy",
        out_dir=out_dir,
        summary=summary,
        report=report,
        checks=checks,
        files=files,
    )
