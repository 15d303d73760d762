"""Case study C's comparison with the paper, its CSV columns and its report text."""

from __future__ import annotations

import math

import numpy as np

from ..report import Check, checks_table
from ..robot import wrap_angle
from ..simulation import energy_scale
from .paper import CASE_C_TIMES

POLICY_RESOURCE = "case_c_policy.json"
"""File name of the shipped policy inside the ``dynmanip.data`` package folder."""

__all__ = ["CSV_COLUMNS", "POLICY_RESOURCE", "comparison", "csv_columns", "section"]

CSV_COLUMNS = (
    "t",
    "q1",
    "q2",
    "q3",
    "qd1",
    "qd2",
    "qd3",
    "tau1",
    "tau2",
    "tau3",
    "xdd_x",
    "xdd_y",
    "x_vel_x",
    "x_vel_y",
    "x_grav_x",
    "x_grav_y",
    "radius",
    "kinetic",
    "potential",
)
"""The first columns of trajectory.csv, in this order (more follow)."""


def comparison(study, ev: dict) -> list[Check]:
    """The paper's account of the lift, claim by claim, against ours."""
    tr, an = study.trajectory, study.analysis
    checks = []
    s = study.success
    checks.append(
        Check(
            claim="the payload is raised to the unstable equilibrium and held",
            paper="straight up (Fig. 5)",
            ours=(
                f"within {math.degrees(s.max_angle_error):.2f} deg, speeds <= "
                f"{s.max_speed:.3f} rad/s over the last {study.task.hold:g} s; upright from "
                f"t = {s.time_upright:.2f} s"
                if s.time_upright is not None
                else f"not upright at the end (error {math.degrees(s.max_angle_error):.1f} deg)"
            ),
            tolerance=(
                f"{math.degrees(study.task.angle_tol):g} deg, {study.task.speed_tol:g} rad/s"
            ),
            passed=s.success,
        )
    )
    margin = float(an.xdd_margin.min())
    margin = 0.0 if abs(margin) < 1e-12 else margin  # on a vertex: no "-0.00"
    checks.append(
        Check(
            claim="every attained acceleration lies in its step's polytope",
            paper="vectors end inside the gray polytopes",
            ours=(
                f"{int(an.inside.sum())}/{len(an.inside)} inside; smallest margin "
                f"{margin:.2g} m/s^2 (0 = on the boundary)"
            ),
            tolerance="polytope tolerance (1e-9 relative)",
            passed=bool(an.inside.all()),
        )
    )
    lim = ev["all_at_limits"]
    checks.append(
        Check(
            claim="all three actuators at their limits early; acceleration at a polytope vertex",
            paper=f"t = {CASE_C_TIMES['all_at_limits']} s",
            ours=(
                f"all at limits from t = {lim['t']:.3f} s; acceleration at a vertex from "
                f"t = {_fmt(lim['t_first_at_vertex'], 3)} s"
                if lim
                else "never"
            ),
            tolerance="both within the first 0.2 s",
            passed=bool(lim and lim["t"] <= 0.2 and lim["t_first_at_vertex"] is not None),
        )
    )
    low = ev["low_velocity"]
    kick = ev["kick"]
    checks.append(
        Check(
            claim="a low-velocity posture before the main phase",
            paper=f"t = {CASE_C_TIMES['low_velocity']} s",
            ours=(
                f"t = {low['t']:.2f} s, kinetic {low['kinetic']:.1f} J "
                f"(vs {low['kinetic_at_kick']:.1f} J at the kick)"
                if low
                else "none"
            ),
            tolerance="kinetic energy < 10% of its value at the kick",
            passed=bool(low and low["kinetic"] < 0.1 * low["kinetic_at_kick"]),
            note=(
                f"our timing differs: the back-swing tops out at {low['t']:.2f} s, the "
                f"paper's at {CASE_C_TIMES['low_velocity']} s"
                if low and abs(low["t"] - CASE_C_TIMES["low_velocity"]) > 0.2
                else ""
            ),
        )
    )
    down = ev["downward"]
    checks.append(
        Check(
            claim="a downward end-effector acceleration toward the singularity",
            paper=f"from t = {CASE_C_TIMES['downward']} s",
            ours=(
                f"t = {down['t_start']:.2f}-{down['t_end']:.2f} s, down to "
                f"{down['min_xdd_y']:.1f} m/s^2"
                if down
                else "none before the kick"
            ),
            tolerance="some xdd_y < 0 between the low-velocity posture and the kick",
            passed=down is not None,
        )
    )
    sing = ev["nearest_singularity"]
    checks.append(
        Check(
            claim="the kick happens near a singularity",
            paper=f"t = {CASE_C_TIMES['kick']} s (links aligned)",
            ours=(
                f"at the kick (peak |x_vel|, t = {kick['t']:.2f} s) sigma_min(J) = "
                f"{kick['sigma_min_J']:.3f} m, links within "
                f"{np.abs(kick['link_angles_deg']).max():.0f} deg of aligned (median on the way "
                f"{kick['sigma_min_J_median_on_the_way']:.2f} m); the nearest singularity, "
                f"sigma_min(J) = {sing['sigma_min_J']:.3f} m, is passed at t = {sing['t']:.2f} s"
            ),
            tolerance="sigma_min(J) at the kick below a quarter of its median on the way",
            passed=kick["sigma_min_J"] < 0.25 * kick["sigma_min_J_median_on_the_way"],
        )
    )
    share = kick["x_vel_norm"] / max(kick["x_grav_norm"], 1e-9)
    up = kick["xdd"][1] > 0 and kick["xdd_angle_from_vertical_deg"] < 30
    checks.append(
        Check(
            claim="a large vertical kick due almost entirely to x_vel",
            paper="|x_vel| >> |x_grav| at the kick (Fig. 6a)",
            ours=(
                f"|x_vel| = {kick['x_vel_norm']:.1f}, |x_grav| = {kick['x_grav_norm']:.1f} m/s^2 "
                f"(ratio {share:.1f}); x_vel {kick['x_vel_angle_from_vertical_deg']:.0f} deg "
                f"from vertical, attained xdd = [{kick['xdd'][0]:.1f}, {kick['xdd'][1]:.1f}]"
            ),
            tolerance="ratio >= 3 and attained xdd upward within 30 deg of vertical",
            passed=bool(share >= 3 and up),
            reason=(
                f"the kick is due to x_vel (ratio {share:.0f}) but our learned swing throws the "
                f"payload diagonally: the attained acceleration points "
                f"{kick['xdd_angle_from_vertical_deg']:.0f} deg from vertical, not within 30."
                if share >= 3
                else f"|x_vel| is only {share:.1f} times |x_grav| at the kick."
            ),
        )
    )
    tf = ev["transfer"]
    checks.append(
        Check(
            claim="then mostly a transfer of kinetic into potential energy",
            paper=f"after about t = {CASE_C_TIMES['transfer']} s (Fig. 6b)",
            ours=(
                f"t = {tf['t_start']:.2f}-{tf['t_end']:.2f} s: +{tf['potential_gained']:.0f} J "
                f"potential, {tf['kinetic_lost']:.0f} J from kinetic, "
                f"{tf['actuator_work']:.0f} J actuator work"
                if tf
                else "no transfer phase"
            ),
            tolerance="more than half the potential gained comes from kinetic energy",
            passed=bool(tf and tf["share_from_kinetic"] and tf["share_from_kinetic"] > 0.5),
            note=(
                f"{tf['share_from_kinetic']:.0%} of the potential gained comes from kinetic "
                "energy: the actuators keep pushing after the kick"
                if tf and tf["share_from_kinetic"] is not None and tf["share_from_kinetic"] <= 0.5
                else ""
            ),
        )
    )
    r_med = float(np.median(an.radius))
    vel_peak = kick["x_vel_norm"]
    checks.append(
        Check(
            claim="the polytope is small (the payload shrinks it)",
            paper="'relatively small size of the acceleration polytope'",
            ours=f"median r* = {r_med:.2f} m/s^2 vs peak |x_vel| = {vel_peak:.1f} m/s^2",
            tolerance="median r* below a quarter of peak |x_vel|",
            passed=r_med < 0.25 * vel_peak,
        )
    )
    err = float(np.abs(tr.energy_error).max())
    checks.append(
        Check(
            claim="energy balance E - E0 = W along the lift",
            paper="(implied by Fig. 6b)",
            ours=f"max |E - E0 - W| = {err:.1e} J",
            tolerance=f"1e-6 of {energy_scale(study.robot):.0f} J",
            passed=err < 1e-6 * energy_scale(study.robot),
        )
    )
    return checks


def csv_columns(study) -> dict:
    """The columns of trajectory.csv, :data:`CSV_COLUMNS` first."""
    tr, an = study.trajectory, study.analysis
    cols = tr.columns()  # t, q1..q3, qd1..qd3 (the States columns)
    for j in range(3):
        cols[f"tau{j + 1}"] = tr.tau[:, j]
    cols["xdd_x"], cols["xdd_y"] = tr.xdd[:, 0], tr.xdd[:, 1]
    cols["x_vel_x"], cols["x_vel_y"] = an.x_vel[:, 0], an.x_vel[:, 1]
    cols["x_grav_x"], cols["x_grav_y"] = an.x_grav[:, 0], an.x_grav[:, 1]
    cols["radius"] = an.radius
    cols["kinetic"] = tr.kinetic
    cols["potential"] = tr.potential
    # Extra columns beyond the required ones.
    cols["total"] = tr.total
    cols["work"] = tr.work
    cols["x"], cols["y"] = tr.x[:, 0], tr.x[:, 1]
    cols["xdd_margin"] = an.xdd_margin
    cols["sigma_min_J"] = an.sigma_min_J
    cols["sigma_min_JML"] = an.sigma_min_JML
    cols["phase"] = np.where(tr.t < study.policy.t_switch, 1, 2)
    assert tuple(cols)[: len(CSV_COLUMNS)] == CSV_COLUMNS
    return cols


def _fmt(v, digits=2):
    return f"{v:.{digits}f}" if v is not None else "n/a"


def section(study, ev: dict, checks: list[Check], prov: dict) -> str:
    """The report section of case C (Markdown)."""
    tr = study.trajectory
    s = study.success
    kick, low, down, tf = ev["kick"], ev["low_velocity"], ev["downward"], ev["transfer"]
    sing = ev["nearest_singularity"]
    lim = ev["all_at_limits"]
    paper = CASE_C_TIMES  # the times Section III-C gives, s
    shown = [c.claim for c in checks if c.passed]
    missing = [c.claim for c in checks if not c.passed]
    lines = [
        "## Case study C: raising a 6.5 kg payload (Figures 5 and 6)",
        "",
        f"The chiacchio3 arm with a {study.robot.payload:g} kg point payload is to swing from "
        f"hanging straight down to straight up under the shipped switching-PD policy "
        f"(`dynmanip/data/{POLICY_RESOURCE}`), simulated for {study.task.duration:g} s with RK4 "
        f"at dt = {study.task.dt * 1e3:g} ms and torques saturated at 100/30/4 N m.  The policy "
        f"was learned from scratch by `{prov.get('command', '?')}` "
        f"({prov.get('method', '?')}, {prov.get('evaluations', '?')} rollouts, seed "
        f"{prov.get('seed', '?')}, {prov.get('wall_time_s', '?')} s); its switch time is "
        f"t = {study.policy.t_switch:.3f} s.",
        "",
        f"**Success criterion**: {study.task.describe()['success']}.  "
        f"Result: **{'met' if s.success else 'NOT met'}** (largest error "
        f"{math.degrees(s.max_angle_error):.2f} deg, largest speed {s.max_speed:.3f} rad/s in "
        f"the window; upright to the end from t = {_fmt(s.time_upright)} s).",
        "",
        "Files: `figure5.png/.svg` (data: `figure5.csv`), `figure6.png/.svg` and `lift.gif` "
        "(data: `trajectory.csv`, every 1 ms step), `summary.json`.",
        "",
        "![Figure 5: frames of the lift with the polytope and the attained acceleration]"
        "(figure5.png)",
        "",
        "*Figure 5 (paper's caption): raising a 6.5 kg payload to the unstable equilibrium.  The "
        "acceleration attained at each frame is an arrow from the end-effector to a point within "
        "the acceleration polytope (gray); close-ups of the polytope are below each frame.  Each "
        "upper panel has its own scale bar: the scale is common except where the polytope, "
        "displaced by x_vel, would leave the panel (the kick, the stretched-out singularity), "
        "and is then reduced just enough.  In a close-up where zero acceleration lies far "
        "outside, an arrow points toward it.*",
        "",
        "![Figure 6: acceleration and energy against time](figure6.png)",
        "",
        "*Figure 6: (a) the acceleration radius r\\* (gray, barely visible: zero almost "
        "throughout), |x_grav| (light) and |x_vel| (heavy); the dashed line marks the kick.  "
        "(b) Potential, kinetic and total energy relative to t = 0, and the actuator work.*",
        "",
        "![The lift, animated](lift.gif)",
        "",
        "### Comparison with the paper's account",
        "",
        checks_table(checks),
        "",
        "What our trajectory shows, in the paper's order:",
        "",
    ]
    if lim:
        vtx = (
            f"it is a vertex of the polytope from t = {lim['t_first_at_vertex']:.3f} s (torques "
            f"{np.round(lim['tau_first_at_vertex'], 0).tolist()} N m)"
            if lim["t_first_at_vertex"] is not None
            else "it is not at a vertex in the first 0.2 s"
        )
        lines.append(
            f"- *All actuators at their limits early*: from t = {lim['t']:.3f} s all three "
            f"torques sit at a limit ({np.round(lim['tau'], 0).tolist()} N m), where the "
            f"attained acceleration is {lim['distance_to_nearest_vertex']:.2g} m/s^2 from the "
            f"nearest vertex (a corner of the torque box need not map to a vertex: of the 8 "
            f"corners, 2 map inside the hexagon); {vtx}.  All three are saturated in "
            f"{100 * lim['fraction_of_first_second']:.0f}% of the first second."
        )
    if low:
        lines.append(
            f"- *Low-velocity posture*: the kinetic energy falls to {low['kinetic']:.1f} J at "
            f"t = {low['t']:.2f} s (paper: about {paper['low_velocity']:.2f} s) in the posture q = "
            f"{np.round(low['q'], 2).tolist()} rad, the top of the back-swing."
        )
    if down:
        lines.append(
            f"- *Downward acceleration toward the singularity*: xdd_y < 0 from t = "
            f"{down['t_start']:.2f} s to {down['t_end']:.2f} s "
            f"(paper: from {paper['downward']:.2f} s), reaching {down['min_xdd_y']:.1f} m/s^2."
        )
    lines.append(
        f"- *The kick*: |x_vel| peaks at {kick['x_vel_norm']:.1f} m/s^2 at t = {kick['t']:.2f} s "
        f"(paper: {paper['kick']:.2f} s), against |x_grav| = {kick['x_grav_norm']:.1f} m/s^2; "
        f"x_vel points {kick['x_vel_angle_from_vertical_deg']:.0f} deg from straight up and the "
        f"attained acceleration is [{kick['xdd'][0]:.1f}, {kick['xdd'][1]:.1f}] m/s^2.  The "
        f"nearest kinematic singularity (smallest sigma_min(J) = {sing['sigma_min_J']:.3f} m) is "
        f"passed at t = {sing['t']:.2f} s with relative link angles q2, q3 = "
        f"{np.round(sing['link_angles_deg'], 1).tolist()} deg (0 = aligned)."
    )
    if tf:
        lines.append(
            f"- *Kinetic into potential energy*: from t = {tf['t_start']:.2f} s (kinetic-energy "
            f"peak after the kick) to {tf['t_end']:.2f} s the potential energy grows by "
            f"{tf['potential_gained']:.0f} J, of which {tf['kinetic_lost']:.0f} J "
            f"({100 * (tf['share_from_kinetic'] or 0):.0f}%) is kinetic energy given up and "
            f"{tf['actuator_work']:.0f} J actuator work."
        )
    q_end = tr.q[-1]
    err = np.degrees(wrap_angle(q_end - study.task.q_goal))
    lines.append(
        f"- *The end*: at t = {tr.t[-1]:g} s the arm is at q = {np.round(q_end, 3).tolist()} rad, "
        f"{np.round(err, 1).tolist()} deg from upright, with joint speeds up to "
        f"{np.abs(tr.qd[-1]).max():.3f} rad/s and {tr.kinetic[-1]:.2f} J of kinetic energy; the "
        f"second PD set's references are q_ref2 = {np.round(study.policy.q_ref2, 3).tolist()} "
        "rad, where a PD law holds the arm at rest (gravity torque balanced by the gain)."
    )
    lines += [
        "",
        f"Shown: {'; '.join(shown) if shown else 'none'}.  "
        f"Not shown: {'; '.join(missing) if missing else 'none'}.",
        "",
        f"Our timing differs from the paper's (its kick is at {paper['kick']:.2f} s, ours at "
        f"{kick['t']:.2f} s): the policy class is the same but the learned parameters, the "
        f"cost and the episode ({study.task.duration:g} s, hold the last "
        f"{study.task.hold:g} s) are ours.  The total energy rises by "
        f"{tr.total[-1] - tr.total[0]:.0f} J (the potential range is "
        f"{energy_scale(study.robot):.0f} J) and the actuators did {tr.work[-1]:.0f} J of work.",
        "",
    ]
    return "\n".join(lines)
