"""Case study B's comparison with the paper and its report text."""

from __future__ import annotations

import numpy as np

from ..analysis import analyze
from ..redundancy import PostureOptimum
from ..report import Check, checks_table
from .paper import CASE_B_MOVING_Q

__all__ = ["checks", "optimum_dict", "pattern", "report"]

LITTLE_DIFFERENCE = 0.10
"""'Little difference': moving within 10 % of stationary."""


def pattern(active: np.ndarray) -> str:
    """Torque saturation at the exit point as text: +, - or 0 per joint."""
    return "".join({1: "+", -1: "-", 0: "0"}[int(v)] for v in active)


def optimum_dict(o: PostureOptimum) -> dict:
    """A posture optimum as JSON-ready values."""
    return {
        "q": o.q.tolist(),
        "qd": o.qd.tolist(),
        "accel": o.accel,
        "accel_other": o.accel_other,
        "margin": o.margin,
        "active": pattern(o.active),
        "grid_accel": o.grid_accel,
        "refined": o.refined,
    }


def _vec(v, digits: int = 3) -> str:
    return "[" + ", ".join(f"{float(a):.{digits}f}" for a in v) + "]"


def checks(data: dict) -> list[Check]:
    sm, s = data["self_motion"], data["search"]
    sb, mb = s.static_best, s.moving_best
    junction = sm.end_configurations()[1]
    near = abs(mb.q[0] - CASE_B_MOVING_Q[0]) <= 0.01 and abs(mb.q[2]) <= 0.15
    ld = data["little_difference"]
    ld_ok = bool(ld.get("holds_at_start")) and ld["distance_to_junction"] <= 0.2
    checks = [
        Check(
            "moving optimum near q = [2.02, -2.34, 0.00], distal links aligned",
            _vec(CASE_B_MOVING_Q, 2),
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


def report(data: dict, checks: list[Check]) -> str:
    """The Markdown section; figure links are relative to the case's folder."""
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

![Figure 3: best static and best moving postures, stationary and moving](figure3.png)

*Figure 3: the polytope and ellipsoids of the best static posture (a, b) and of the best moving
posture (c, d), stationary (a, c) and moving (b, d); the horizontal line is the largest leftward
acceleration, from the end-effector to the polytope's boundary.  Data: `figure3.csv`.*

![Figure 4: the largest leftward acceleration along the self-motion](figure4.png)

*Figure 4: the largest leftward acceleration at each q1, stationary (gray) and moving (black);
arrows mark the postures of Figure 3, the inset zooms on the last 0.03 rad before the links
straighten.  Data: `figure4.csv` (and `other_branch.csv` for the q3 > 0 branch).*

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
