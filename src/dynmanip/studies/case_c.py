"""Case study C of the paper: raising a 6.5 kg payload (Section III-C, Figures 5 and 6).

The chiacchio3 arm with a 6.5 kg point payload at the tip swings from
hanging straight down to straight up under a switching-PD policy learned by
direct policy search (``dynmanip lift``).  The repository ships one learned
policy (``dynmanip/data/case_c_policy.json``), so this study needs no
learning: it simulates that policy, analyses every time step a posteriori
(polytope corrected for gravity and velocity, x_vel, x_grav, r*, the
attained acceleration and where it sits in the polytope, energies and
actuator work), draws Figures 5 and 6 and an animation, and compares the
movement with the paper's account.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from ..control import SwitchingPDPolicy
from ..learning import LiftTask, SuccessReport, lift_cost, lift_success, rollout, wrap_angle
from ..report import Check, StudyResult, checks_table, save_figure, write_csv, write_json
from ..robot import Robot, load_robot
from ..simulation import Trajectory, TrajectoryAnalysis, analyze_trajectory, energy_scale

__all__ = [
    "PAYLOAD",
    "POLICY_RESOURCE",
    "CSV_COLUMNS",
    "LiftStudy",
    "load_shipped_policy",
    "simulate_lift",
    "events",
    "figure5",
    "figure6",
    "animate",
    "run",
]

PAYLOAD = 6.5
POLICY_RESOURCE = "case_c_policy.json"
"""File name of the shipped policy inside the ``dynmanip.data`` package folder."""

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

SINGULAR_CLEARANCE = 0.3
"""Tip distance (m) from the hanging and upright positions inside which a singularity
is not counted as "passed" (both end postures are singular themselves)."""

#: Times the paper gives for the features of the movement (Section III-C), in s.
PAPER_TIMES = {
    "all_at_limits": 0.05,
    "low_velocity": 0.40,
    "downward": 0.75,
    "kick": 0.92,
    "transfer": 1.5,
}


@dataclass(frozen=True)
class LiftStudy:
    """The simulated lift and its analysis.

    Attributes
    ----------
    robot : Robot
    task : LiftTask
    policy : SwitchingPDPolicy
    trajectory : Trajectory
    analysis : TrajectoryAnalysis
    success : SuccessReport
    cost : float
    """

    robot: Robot
    task: LiftTask
    policy: SwitchingPDPolicy
    trajectory: Trajectory
    analysis: TrajectoryAnalysis
    success: SuccessReport
    cost: float


def load_shipped_policy() -> SwitchingPDPolicy:
    """The learned policy shipped with dynmanip (see its ``learning`` metadata)."""
    ref = resources.files("dynmanip").joinpath("data", POLICY_RESOURCE)
    with resources.as_file(ref) as path:
        return SwitchingPDPolicy.from_json(path)


def _task_for(policy: SwitchingPDPolicy, payload: float | None = None):
    """The robot and lift task recorded in a policy file's metadata."""
    if payload is None:
        payload = float(policy.metadata.get("payload_kg", PAYLOAD))
    robot = load_robot(str(policy.metadata.get("robot", "chiacchio3")), payload=payload)
    task_meta = policy.metadata.get("task", {})
    task = LiftTask(
        robot,
        duration=float(task_meta.get("duration_s", LiftTask.duration)),
        dt=float(task_meta.get("dt_s", LiftTask.dt)),
    )
    return robot, task


def simulate_shipped_policy() -> SimpleNamespace:
    """The shipped policy's lift, simulated without the per-step analysis.

    Used by the velocity-map study to put its a priori bound beside the
    actual r* along the lift.  Returns an object with ``t`` (T,), ``q`` and
    ``qd`` (T, n) and the ``robot`` (the arm with its payload).
    """
    policy = load_shipped_policy()
    robot, task = _task_for(policy)
    traj = rollout(policy, task)
    return SimpleNamespace(t=traj.t, q=traj.q, qd=traj.qd, robot=robot)


def simulate_lift(policy: SwitchingPDPolicy | None = None, *, payload: float | None = None):
    """Simulate a lift policy (the shipped one by default) and analyse every step.

    Parameters
    ----------
    policy : SwitchingPDPolicy, optional
    payload : float, optional
        Payload in kg; by default the one recorded in the policy file, else 6.5.

    Returns
    -------
    LiftStudy
    """
    policy = load_shipped_policy() if policy is None else policy
    robot, task = _task_for(policy, payload)
    traj = rollout(policy, task)
    return LiftStudy(
        robot=robot,
        task=task,
        policy=policy,
        trajectory=traj,
        analysis=analyze_trajectory(robot, traj),
        success=lift_success(traj, task),
        cost=lift_cost(traj, task),
    )


# --------------------------------------------------------------------- events
def events(study: LiftStudy) -> dict:
    """Times and values of the features the paper describes, found in our trajectory.

    Returns a JSON-ready dict with

    * ``all_at_limits``: first time all actuators sit at a torque limit, and
      whether the attained acceleration is then a polytope vertex;
    * ``kick``: the sample of peak |x_vel| with |x_vel|, |x_grav|, the
      attained acceleration and the share of the bias due to velocity;
    * ``low_velocity``: the kinetic-energy minimum between the first
      0.1 s and the kick;
    * ``downward``: the start of the last stretch of downward end-effector
      acceleration before the kick;
    * ``nearest_singularity``: minimum of sigma_min(J) and of
      sigma_min(J M^-1 L) (time and configuration);
    * ``transfer``: from the kick's end to the first time upright, the
      potential energy gained and how much of it came from kinetic energy
      rather than actuator work.
    """
    tr, an = study.trajectory, study.analysis
    t = tr.t
    out: dict = {}

    all_lim = tr.at_limit.all(axis=1)
    idx = np.flatnonzero(all_lim)
    if idx.size:
        i = int(idx[0])
        gaps = np.array([_vertex_gap(an.polytopes[j], tr.xdd[j]) for j in idx])
        tol = 1e-6 * (1.0 + np.array([np.abs(an.polytopes[j].vertices).max() for j in idx]))
        at_v = gaps < tol
        early = idx[(t[idx] <= 0.2) & at_v]
        v = int(early[0]) if early.size else None
        out["all_at_limits"] = {
            "t": float(t[i]),
            "tau": tr.tau[i],
            "xdd": tr.xdd[i],
            "distance_to_nearest_vertex": float(gaps[0]),
            "at_vertex": bool(at_v[0]),
            "t_first_at_vertex": float(t[v]) if v is not None else None,
            "tau_first_at_vertex": tr.tau[v] if v is not None else None,
            "fraction_of_first_second": float(all_lim[t <= 1.0].mean()),
            "fraction_at_vertex": float(at_v.mean()),
        }
    else:
        out["all_at_limits"] = None

    vel = np.linalg.norm(an.x_vel, axis=1)
    grav = np.linalg.norm(an.x_grav, axis=1)
    k = int(np.argmax(vel))
    out["kick"] = {
        "t": float(t[k]),
        "x_vel_norm": float(vel[k]),
        "x_grav_norm": float(grav[k]),
        "x_vel": an.x_vel[k],
        "x_grav": an.x_grav[k],
        "xdd": tr.xdd[k],
        "x_vel_angle_from_vertical_deg": float(
            math.degrees(math.atan2(abs(an.x_vel[k, 0]), an.x_vel[k, 1]))
        ),
        "xdd_angle_from_vertical_deg": float(
            math.degrees(math.atan2(abs(tr.xdd[k, 0]), tr.xdd[k, 1]))
        ),
        "radius": float(an.radius[k]),
        "q": tr.q[k],
        "sigma_min_J": float(an.sigma_min_J[k]),
        "link_angles_deg": np.degrees(wrap_angle(tr.q[k, 1:])),
    }

    lo = np.searchsorted(t, 0.1)
    if k > lo + 1:
        j = int(lo + np.argmin(tr.kinetic[lo:k]))
        out["low_velocity"] = {
            "t": float(t[j]),
            "kinetic": float(tr.kinetic[j]),
            "joint_speed_norm": float(np.linalg.norm(tr.qd[j])),
            "kinetic_at_kick": float(tr.kinetic[k]),
            "q": tr.q[j],
        }
        down = tr.xdd[j:k, 1] < 0
        if down.any():
            last_down = int(np.flatnonzero(down)[-1])
            start = last_down
            while start > 0 and down[start - 1]:
                start -= 1
            out["downward"] = {
                "t_start": float(t[j + start]),
                "t_end": float(t[j + last_down]),
                "min_xdd_y": float(tr.xdd[j:k, 1].min()),
            }
        else:
            out["downward"] = None
    else:
        out["low_velocity"] = None
        out["downward"] = None

    # Hanging straight down and standing straight up are themselves singular (all links
    # aligned); the singularity "passed" is the nearest one on the way: with the tip more
    # than SINGULAR_CLEARANCE from where it hangs and from where it ends up.
    up = study.success.time_upright
    end = int(np.searchsorted(t, up)) if up is not None else len(t) - 1
    x_down = study.robot.position(study.task.q_start)
    x_up = study.robot.position(study.task.q_goal)
    away = (np.linalg.norm(tr.x - x_down, axis=1) > SINGULAR_CLEARANCE) & (
        np.linalg.norm(tr.x - x_up, axis=1) > SINGULAR_CLEARANCE
    )
    away[end:] = False
    cand = np.flatnonzero(away) if away.any() else np.arange(len(t))
    s = int(cand[np.argmin(an.sigma_min_J[cand])])
    s2 = int(cand[np.argmin(an.sigma_min_JML[cand])])
    out["kick"]["sigma_min_J_median_on_the_way"] = float(np.median(an.sigma_min_J[cand]))
    out["nearest_singularity"] = {
        "t": float(t[s]),
        "sigma_min_J": float(an.sigma_min_J[s]),
        "q": tr.q[s],
        "link_angles_deg": np.degrees(wrap_angle(tr.q[s, 1:])),
        "t_min_sigma_JML": float(t[s2]),
        "sigma_min_JML": float(an.sigma_min_JML[s2]),
        "q_min_sigma_JML": tr.q[s2],
        "window": [float(t[cand[0]]), float(t[cand[-1]])],
    }

    # The kick ends where the kinetic energy peaks after it.
    if end > k:
        p = int(k + np.argmax(tr.kinetic[k:end]))
        d_pot = float(tr.potential[end] - tr.potential[p])
        d_kin = float(tr.kinetic[end] - tr.kinetic[p])
        d_work = float(tr.work[end] - tr.work[p])
        out["transfer"] = {
            "t_start": float(t[p]),
            "t_end": float(t[end]),
            "potential_gained": d_pot,
            "kinetic_lost": -d_kin,
            "actuator_work": d_work,
            "share_from_kinetic": -d_kin / d_pot if d_pot > 0 else None,
        }
    else:
        out["transfer"] = None
    return out


def _vertex_gap(P, x) -> float:
    return float(np.min(np.linalg.norm(P.vertices - x, axis=1)))


# ------------------------------------------------------------------- figures
def _frames(study: LiftStudy, ev: dict, count: int = 8) -> list[tuple[int, str]]:
    """(sample index, label) for the frames of Figure 5.

    The paper's features first (its first frame time 0.05 s, all actuators at
    their limits, the low-velocity posture, the start of the downward
    acceleration, the nearest singularity, the kick), at least 0.1 s apart,
    then evenly spaced frames from the kick to the end.
    """
    t = study.trajectory.t
    keys = [(0.05, "")]
    for key, field, label in (
        ("all_at_limits", "t", "all at limits"),
        ("low_velocity", "t", "low velocity"),
        ("downward", "t_start", "downward"),
        ("nearest_singularity", "t", "near singular"),
        ("kick", "t", "kick"),
    ):
        if ev.get(key):
            keys.append((float(ev[key][field]), label))
    keys.sort()
    picked: list[tuple[float, str]] = []
    for time_, label in keys:
        if picked and time_ - picked[-1][0] < 0.1:
            if label:
                merged = f"{picked[-1][1]}, {label}" if picked[-1][1] else label
                picked[-1] = (picked[-1][0], merged)
            continue
        picked.append((time_, label))
    picked = picked[:count]
    last = picked[-1][0]
    rest = count - len(picked)
    picked += [(float(x), "") for x in np.linspace(last, float(t[-1]), rest + 1)[1:]]
    return [(int(np.argmin(np.abs(t - time_))), label) for time_, label in picked]


def _accel_scale(study: LiftStudy, idx) -> float:
    """Metres of drawing per m/s^2: half the drawn polytopes reach < 1.2 m from the tip.

    Set by the median of the polytopes' extents, not by their
    maximum or the acceleration vectors: at the kick both are tens of times
    larger than elsewhere, and a common scale set by them would shrink the
    other polytopes to dots.  Vectors longer than :data:`MAX_ARROW` are drawn
    shortened and labelled.
    """
    an = study.analysis
    ext = np.array([float(np.abs(an.polytopes[i].vertices).max()) for i in idx])
    return 1.2 / max(float(np.percentile(ext, 50)), 1e-9)


MAX_ARROW = 1.0
"""Longest acceleration arrow drawn in the workspace panels, m of drawing."""


def _arrow(xdd, scale: float) -> tuple[np.ndarray, bool]:
    v = scale * np.asarray(xdd)
    length = float(np.linalg.norm(v))
    if length > MAX_ARROW:
        return v * (MAX_ARROW / length), True
    return v, False


def figure5(study: LiftStudy, ev: dict | None = None):
    """Figure 5: frames of the lift with the polytope and the attained acceleration.

    Upper row: the arm at each frame's time, its acceleration polytope
    (gray) drawn at the end-effector and the attained acceleration as a
    vector from the end-effector, at a common scale.  Lower row: close-ups
    of each polytope in acceleration coordinates (m/s^2), with the attained
    acceleration, x_bias (the polytope's centre) and zero acceleration.
    Returns the figure.
    """
    import matplotlib.pyplot as plt

    from ..plotting import plot_arm, plot_point, plot_polytope, plot_vector

    ev = events(study) if ev is None else ev
    tr, an = study.trajectory, study.analysis
    frames = _frames(study, ev)
    idx = [i for i, _ in frames]
    scale = _accel_scale(study, idx)
    k = len(idx)
    fig, axes = plt.subplots(2, k, figsize=(2.1 * k, 5.2), gridspec_kw={"height_ratios": [1.4, 1]})
    reach = float(np.sum(study.robot.lengths))
    for col, (i, label) in enumerate(frames):
        ax = axes[0, col]
        ax.set_aspect("equal")
        pts = study.robot.link_points(tr.q[i])[:, :2]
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
        f"Raising a {study.robot.payload:g} kg payload: polytope (gray) and attained "
        f"acceleration (arrow); upper row drawn at {scale * 100:.2g} cm per m/s$^2$, "
        f"base at the square",
        fontsize=10,
    )
    fig.tight_layout()
    return fig


def figure6(study: LiftStudy, ev: dict | None = None):
    """Figure 6: (a) r*, |x_grav|, |x_vel| and (b) potential, kinetic, total energy vs time.

    Line styles follow the paper: r* gray, |x_grav| light, |x_vel| heavy;
    potential light, kinetic heavy, total gray.  The actuator work is added
    dashed in (b).  Returns the figure.
    """
    import matplotlib.pyplot as plt

    ev = events(study) if ev is None else ev
    tr, an = study.trajectory, study.analysis
    fig, (a, b) = plt.subplots(2, 1, figsize=(6.4, 6.4), sharex=True)
    a.plot(tr.t, an.radius, color="0.6", lw=1.5, label="$r^*$")
    a.plot(
        tr.t, np.linalg.norm(an.x_grav, axis=1), color="k", lw=0.8, label=r"$\|\ddot x_{grav}\|$"
    )
    a.plot(tr.t, np.linalg.norm(an.x_vel, axis=1), color="k", lw=2.2, label=r"$\|\ddot x_{vel}\|$")
    a.set_ylabel("acceleration, m/s$^2$")
    a.set_title("(a) acceleration radius and bias magnitudes", fontsize=10)
    if ev.get("kick"):
        a.axvline(ev["kick"]["t"], color="0.8", lw=0.8, zorder=0)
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


def animate(study: LiftStudy, path: Path, *, frames: int = 80, fps: int = 16) -> Path:
    """Write a GIF of the lift with the polytope and acceleration vector moving with the arm."""
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.patches import Polygon

    tr, an = study.trajectory, study.analysis
    idx = np.unique(np.linspace(0, len(tr) - 1, frames).round().astype(int))
    scale = _accel_scale(study, range(len(tr)))
    reach = float(np.sum(study.robot.lengths)) + 0.4
    fig, ax = plt.subplots(figsize=(4.0, 4.0), dpi=72)
    ax.set_aspect("equal")
    ax.set_xlim(-reach, reach)
    ax.set_ylim(-reach, reach)
    ax.set_xticks([])
    ax.set_yticks([])
    (path_line,) = ax.plot([], [], color="0.75", lw=0.8)
    poly = Polygon(np.zeros((3, 2)), closed=True, facecolor="0.82", edgecolor="0.3", zorder=2)
    ax.add_patch(poly)
    (arm,) = ax.plot([], [], "-o", color="k", lw=2.5, markersize=4, mfc="white", zorder=4)
    (vec,) = ax.plot([], [], color="k", lw=1.4, zorder=5)
    (tip,) = ax.plot([], [], "o", color="k", markersize=5, zorder=6)
    label = ax.text(0.03, 0.95, "", transform=ax.transAxes, fontsize=9, va="top")

    def draw(f):
        i = int(idx[f])
        pts = study.robot.link_points(tr.q[i])[:, :2]
        x = tr.x[i]
        poly.set_xy(x + scale * an.polytopes[i].vertices)
        arm.set_data(pts[:, 0], pts[:, 1])
        end = x + _arrow(tr.xdd[i], scale)[0]
        vec.set_data([x[0], end[0]], [x[1], end[1]])
        tip.set_data([x[0]], [x[1]])
        path_line.set_data(tr.x[: i + 1, 0], tr.x[: i + 1, 1])
        label.set_text(f"t = {tr.t[i]:.2f} s")
        return poly, arm, vec, tip, path_line, label

    anim = FuncAnimation(fig, draw, frames=len(idx), blit=False)
    anim.save(str(path), writer=PillowWriter(fps=fps))
    plt.close(fig)
    return Path(path)


# ---------------------------------------------------------------------- run
def _checks(study: LiftStudy, ev: dict) -> list[Check]:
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
            paper=f"t = {PAPER_TIMES['all_at_limits']} s",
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
            paper=f"t = {PAPER_TIMES['low_velocity']} s",
            ours=(
                f"t = {low['t']:.2f} s, kinetic {low['kinetic']:.1f} J "
                f"(vs {low['kinetic_at_kick']:.1f} J at the kick)"
                if low
                else "none"
            ),
            tolerance="kinetic energy < 10% of its value at the kick",
            passed=bool(low and low["kinetic"] < 0.1 * low["kinetic_at_kick"]),
            note="our timing differs: the learned swing is slower than the paper's",
        )
    )
    down = ev["downward"]
    checks.append(
        Check(
            claim="a downward end-effector acceleration toward the singularity",
            paper=f"from t = {PAPER_TIMES['downward']} s",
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
            paper=f"t = {PAPER_TIMES['kick']} s (links aligned)",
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
        )
    )
    tf = ev["transfer"]
    checks.append(
        Check(
            claim="then mostly a transfer of kinetic into potential energy",
            paper=f"after about t = {PAPER_TIMES['transfer']} s (Fig. 6b)",
            ours=(
                f"t = {tf['t_start']:.2f}-{tf['t_end']:.2f} s: +{tf['potential_gained']:.0f} J "
                f"potential, {tf['kinetic_lost']:.0f} J from kinetic, "
                f"{tf['actuator_work']:.0f} J actuator work"
                if tf
                else "no transfer phase"
            ),
            tolerance="more than half the potential gained comes from kinetic energy",
            passed=bool(tf and tf["share_from_kinetic"] and tf["share_from_kinetic"] > 0.5),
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


def _csv_columns(study: LiftStudy) -> dict:
    tr, an = study.trajectory, study.analysis
    cols = {"t": tr.t}
    for j in range(3):
        cols[f"q{j + 1}"] = tr.q[:, j]
    for j in range(3):
        cols[f"qd{j + 1}"] = tr.qd[:, j]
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


def _report(study: LiftStudy, ev: dict, checks: list[Check], prov: dict) -> str:
    tr = study.trajectory
    s = study.success
    kick, low, down, tf = ev["kick"], ev["low_velocity"], ev["downward"], ev["transfer"]
    sing = ev["nearest_singularity"]
    lim = ev["all_at_limits"]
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
        "Files: `figure5.png` (frames with polytope and attained acceleration; close-ups below), "
        "`figure6.png` ((a) r*, |x_grav|, |x_vel|; (b) energies), `lift.gif`, `trajectory.csv` "
        "(every 1 ms step), `summary.json`.",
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
            f"t = {low['t']:.2f} s (paper: about 0.40 s) in the posture q = "
            f"{np.round(low['q'], 2).tolist()} rad, the top of the back-swing."
        )
    if down:
        lines.append(
            f"- *Downward acceleration toward the singularity*: xdd_y < 0 from t = "
            f"{down['t_start']:.2f} s to {down['t_end']:.2f} s (paper: from 0.75 s), reaching "
            f"{down['min_xdd_y']:.1f} m/s^2."
        )
    lines.append(
        f"- *The kick*: |x_vel| peaks at {kick['x_vel_norm']:.1f} m/s^2 at t = {kick['t']:.2f} s "
        f"(paper: 0.92 s), against |x_grav| = {kick['x_grav_norm']:.1f} m/s^2; x_vel points "
        f"{kick['x_vel_angle_from_vertical_deg']:.0f} deg from straight up and the attained "
        f"acceleration is [{kick['xdd'][0]:.1f}, {kick['xdd'][1]:.1f}] m/s^2.  The nearest "
        f"kinematic singularity (smallest sigma_min(J) = {sing['sigma_min_J']:.3f} m) is passed at "
        f"t = {sing['t']:.2f} s with relative link angles q2, q3 = "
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
        f"Our timing differs from the paper's (its kick is at 0.92 s, ours at "
        f"{kick['t']:.2f} s): the policy class is the same but the learned parameters, the "
        f"cost and the episode ({study.task.duration:g} s, hold the last "
        f"{study.task.hold:g} s) are ours.  The total energy rises by "
        f"{tr.total[-1] - tr.total[0]:.0f} J (the potential range is "
        f"{energy_scale(study.robot):.0f} J) and the actuators did {tr.work[-1]:.0f} J of work.",
        "",
    ]
    return "\n".join(lines)


def run(out_dir: Path) -> StudyResult:
    """Reproduce case study C into ``out_dir`` (no learning; seconds)."""
    import matplotlib

    matplotlib.use("Agg")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    study = simulate_lift()
    ev = events(study)
    checks = _checks(study, ev)
    files = []
    files += save_figure(figure5(study, ev), out_dir / "figure5")
    files += save_figure(figure6(study, ev), out_dir / "figure6")
    files.append(animate(study, out_dir / "lift.gif"))
    files.append(write_csv(out_dir / "trajectory.csv", _csv_columns(study)))
    tr = study.trajectory
    prov = dict(study.policy.metadata.get("learning", {}))
    summary = {
        "success": study.success.success,
        "criterion": study.task.describe()["success"],
        "cost": study.cost,
        "time_upright_s": study.success.time_upright,
        "hold_max_angle_error_deg": math.degrees(study.success.max_angle_error),
        "hold_max_speed_rad_s": study.success.max_speed,
        "final_state": {"t": float(tr.t[-1]), "q": tr.q[-1], "qd": tr.qd[-1]},
        "peak_x_vel": {"norm": ev["kick"]["x_vel_norm"], "t": ev["kick"]["t"]},
        "nearest_singularity": ev["nearest_singularity"],
        "events": ev,
        "all_xdd_inside_polytope": bool(study.analysis.inside.all()),
        "min_xdd_margin": float(study.analysis.xdd_margin.min()),
        "max_energy_balance_error_J": float(np.abs(tr.energy_error).max()),
        "max_torque_excess": float(
            np.maximum(tr.tau - tr.tau_max, tr.tau_min - tr.tau).max(initial=0.0)
        ),
        "policy": study.policy.to_dict()["policy"],
        "provenance": prov,
        "checks": checks,
    }
    files.append(write_json(out_dir / "summary.json", summary))
    report = _report(study, ev, checks, prov)
    (out_dir / "report.md").write_text(report)
    return StudyResult(
        name="case-c",
        title="Raising a 6.5 kg payload",
        out_dir=out_dir,
        summary=summary,
        report=report,
        checks=checks,
        files=files,
    )
