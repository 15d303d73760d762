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
from ..plotting import figure3, figure4
from ..redundancy import (
    Planar3SelfMotion,
    PostureSearch,
    planar3_self_motion,
    posture_search,
    refine_posture,
)
from ..report import StudyResult, save_figure, write_csv, write_json
from ..robot import chiacchio3
from ._case_b_report import LITTLE_DIFFERENCE, optimum_dict, pattern
from ._case_b_report import checks as comparison
from ._case_b_report import report as section
from .paper import CASE_A_Q, CASE_B_DIRECTION, CASE_B_DRIVE, CASE_B_MOVING_Q, CASE_B_SPEED

__all__ = ["GRID_POINTS", "SENSITIVITY_POINTS", "compute", "run"]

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

SCALE = 0.005
"""Drawing scale of accelerations in Fig. 3: m per m/s^2 (1 m drawn = 200 m/s^2)."""

DIRECTION, DRIVE, SPEED = CASE_B_DIRECTION, CASE_B_DRIVE, CASE_B_SPEED


def _q1_index(search: PostureSearch) -> np.ndarray:
    return search.q[:, 0]


def _extrema(values: np.ndarray, active: np.ndarray) -> list[dict]:
    """Local extrema of a sampled curve and whether the exit constraint changes there."""
    out = []
    pats = [pattern(a) for a in active]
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
    pats = [pattern(a) for a in active]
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
    sm = planar3_self_motion(robot.lengths, CASE_A_Q)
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
                    "from": pattern(act[i - 1]),
                    "to": pattern(act[i]),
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


def _figure3(data: dict, out_dir: Path) -> list[Path]:
    """Fig. 3 (best static and moving postures, at rest and moving) and its data."""
    robot, s = data["robot"], data["search"]
    sb, mb = s.static_best, s.moving_best
    specs = [
        ("a", "best static posture, stationary", sb.q, None),
        ("b", "best static posture, moving", sb.q, sb.qd),
        ("c", "best moving posture, stationary", mb.q, None),
        ("d", "best moving posture, moving", mb.q, mb.qd),
    ]
    rows: dict[str, list] = {k: [] for k in ("panel", "item", "index", "x", "y", "unit")}

    def add(panel, item, pts, unit):
        for i, p in enumerate(np.atleast_2d(pts)):
            rows["panel"].append(panel)
            rows["item"].append(item)
            rows["index"].append(i)
            rows["x"].append(float(p[0]))
            rows["y"].append(float(p[1]))
            rows["unit"].append(unit)

    panels = []
    for key, label, q, qd in specs:
        a = analyze(robot, q, qd, direction=DIRECTION)
        arm = robot.link_points(q)[:, :2]
        t = a.directional.max
        value = "line misses" if t is None else f"{t:.1f} m/s²"
        title = f"({key}) {label}: {value}\nq = [{q[0]:.3f}, {q[1]:.3f}, {q[2]:.3f}]"
        panels.append((title, a, arm))
        add(key, "arm_point", arm, "m")
        add(key, "polytope_vertex", a.polytope.vertices, "m/s^2")
        add(key, "ellipsoid_boundary", a.ellipsoid.boundary(120), "m/s^2")
        if qd is not None:
            add(key, "gravity_ellipsoid_boundary", a.ellipsoid_gravity_only.boundary(120), "m/s^2")
        add(key, "x_bias", a.x_bias, "m/s^2")
        if t is not None:
            add(key, "leftward_line", np.array([[0.0, 0.0], t * a.directional.direction]), "m/s^2")
    stem = out_dir / "figure3"
    files = save_figure(figure3(panels, scale=SCALE), stem)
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
        "static_active": np.array([pattern(a) for a in s.static_active]),
        "moving_active": np.array([pattern(a) for a in s.moving_active]),
        "static_margin": s.static_margin,
        "moving_margin": s.moving_margin,
        "grid": np.full(len(s.q), grid),
    }


def _figure4(data: dict, out_dir: Path) -> list[Path]:
    """Fig. 4 (the largest leftward acceleration along the self-motion) and its data."""
    sm, s, o, z = data["self_motion"], data["search"], data["other_search"], data["zoom"]
    sb, mb = s.static_best, s.moving_best
    # The main grid, with its last ZOOM_WIDTH rad replaced by the dense sweep.
    main, dense = _columns(s, "main"), _columns(z, "dense")
    keep = main["q1"] < dense["q1"][0]
    cols = {k: np.concatenate([main[k][keep], dense[k]]) for k in main}
    marks = [(sb.q[0], sb.accel, "(a, b)"), (mb.q[0], mb.accel, "(c, d)")]
    zoom = {"q1": z.q[:, 0], "static_accel": z.static_accel, "moving_accel": z.moving_accel}
    fig = figure4(
        cols,
        zoom,
        marks=marks,
        q1_range=(sm.q1_min, sm.q1_max),
        best=(mb.q[0], mb.accel),
        zoom_width=ZOOM_WIDTH,
    )
    stem = out_dir / "figure4"
    files = save_figure(fig, stem)
    files.append(write_csv(stem.with_suffix(".csv"), cols))
    files.append(write_csv(out_dir / "other_branch.csv", _columns(o, "main")))
    return files


def run(out_dir: Path) -> StudyResult:
    """Reproduce case study B into ``out_dir``: Figures 3 and 4, CSVs, summary.json.

    Returns
    -------
    StudyResult
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    data = compute()
    s, o = data["search"], data["other_search"]
    sm = data["self_motion"]
    files = _figure3(data, out_dir) + _figure4(data, out_dir)
    checks = comparison(data)
    summary = {
        "static_best_q": s.static_best.q,
        "static_best_accel": s.static_best.accel,
        "moving_best_q": s.moving_best.q,
        "moving_best_accel": s.moving_best.accel,
        "moving_at_static_best": s.static_best.accel_other,
        "static_at_moving_best": s.moving_best.accel_other,
        "ratio": s.ratio,
        "static_best": optimum_dict(s.static_best),
        "moving_best": optimum_dict(s.moving_best),
        "paper_moving_q": CASE_B_MOVING_Q,
        "direction": DIRECTION,
        "drive_joint": DRIVE + 1,
        "speed": SPEED,
        "start_q": CASE_A_Q,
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
            "static_best": optimum_dict(o.static_best),
            "moving_best": optimum_dict(o.moving_best),
            "ratio": o.ratio,
        },
        "checks": checks,
    }
    files.append(write_json(out_dir / "summary.json", summary))
    # Links relative to this folder; the combined OUT/report.md rewrites them (relink).
    report = section(data, checks)
    (out_dir / "report.md").write_text(report)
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
