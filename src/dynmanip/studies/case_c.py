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

import numpy as np

from ..lift import LiftTask, SuccessReport, SwitchingPDPolicy, lift_cost, lift_success, rollout
from ..plotting import animate_lift, figure5, figure6, lift_frame_scales
from ..report import StudyResult, portable_command, save_figure, write_csv, write_json
from ..robot import PlanarChain, load_robot, wrap_angle
from ..simulation import Trajectory, TrajectoryAnalysis, analyze_trajectory
from ._case_c_report import CSV_COLUMNS, POLICY_RESOURCE, comparison, csv_columns, section
from .paper import CASE_C_PAYLOAD

__all__ = [
    "CSV_COLUMNS",
    "POLICY_RESOURCE",
    "LiftStudy",
    "events",
    "frames",
    "load_shipped_policy",
    "run",
    "shipped_lift",
    "simulate_lift",
]

SINGULAR_CLEARANCE = 0.3
"""Tip distance (m) from the hanging and upright positions inside which a singularity
is not counted as "passed" (both end postures are singular themselves)."""


@dataclass(frozen=True)
class LiftStudy:
    """The simulated lift and its analysis.

    Attributes
    ----------
    robot : PlanarChain
    task : LiftTask
    policy : SwitchingPDPolicy
    trajectory : Trajectory
    analysis : TrajectoryAnalysis
    success : SuccessReport
    cost : float
    """

    robot: PlanarChain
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
        payload = float(policy.metadata.get("payload_kg", CASE_C_PAYLOAD))
    robot = load_robot(str(policy.metadata.get("robot", "chiacchio3")), payload=payload)
    task_meta = policy.metadata.get("task", {})
    task = LiftTask(
        robot,
        duration=float(task_meta.get("duration_s", LiftTask.duration)),
        dt=float(task_meta.get("dt_s", LiftTask.dt)),
    )
    return robot, task


def shipped_lift() -> tuple[PlanarChain, Trajectory]:
    """The arm with its payload and the shipped policy's lift, simulated (no analysis)."""
    policy = load_shipped_policy()
    robot, task = _task_for(policy)
    return robot, rollout(policy, task)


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
    x_down = study.robot.forward_kinematics(study.task.q_start)
    x_up = study.robot.forward_kinematics(study.task.q_goal)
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


def frames(study: LiftStudy, ev: dict, count: int = 8) -> list[tuple[int, str]]:
    """(sample index, label) for the frames of Figure 5.

    The paper's features first (its first frame time 0.05 s, all actuators at
    their limits, the low-velocity posture, the start of the downward
    acceleration, the nearest singularity, the kick), at least 0.1 s apart,
    then evenly spaced frames up to the time the arm is upright, and the end.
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
    last, end = picked[-1][0], float(t[-1])
    rest = count - len(picked)
    # The rest up to the time the arm is upright (the transfer phase), and the end.
    up = study.success.time_upright
    if rest >= 2 and up is not None and last < up < end:
        picked += [(float(x), "") for x in np.linspace(last, up, rest)[1:]]
        picked[-1] = (picked[-1][0], "upright")
        picked.append((end, "end"))
    else:
        picked += [(float(x), "") for x in np.linspace(last, end, rest + 1)[1:]]
    return [(int(np.argmin(np.abs(t - time_))), label) for time_, label in picked]


def _figure5_columns(study: LiftStudy, shown: list[tuple[int, str]], reach: float) -> dict:
    """Everything Figure 5 draws, one row per point (long format).

    ``item`` is ``arm_point`` (m), ``end_effector`` (m), ``polytope_vertex``,
    ``x_bias`` or ``xdd`` (m/s^2); ``scale`` is the frame's drawing scale in
    m per m/s^2 (a point ``a`` is drawn at ``end_effector + scale * a``).
    """
    tr, an, robot = study.trajectory, study.analysis, study.robot
    idx = [i for i, _ in shown]
    scales = lift_frame_scales(tr, an, idx, reach=reach)
    cols: dict[str, list] = {
        k: [] for k in ("frame", "t", "label", "scale", "item", "index", "x", "y", "unit")
    }

    def add(frame, i, label, scale, item, pts, unit):
        for k, p in enumerate(np.atleast_2d(pts)):
            for key, val in zip(cols, (frame, float(tr.t[i]), label, float(scale), item, k,
                                       float(p[0]), float(p[1]), unit)):  # fmt: skip
                cols[key].append(val)

    for f, ((i, label), s) in enumerate(zip(shown, scales)):
        add(f + 1, i, label, s, "arm_point", robot.link_points(tr.q[i])[:, :2], "m")
        add(f + 1, i, label, s, "end_effector", tr.x[i], "m")
        add(f + 1, i, label, s, "polytope_vertex", an.polytopes[i].vertices, "m/s^2")
        add(f + 1, i, label, s, "x_bias", an.polytopes[i].center, "m/s^2")
        add(f + 1, i, label, s, "xdd", tr.xdd[i], "m/s^2")
    return cols


def run(out_dir: Path) -> StudyResult:
    """Reproduce case study C into ``out_dir`` (no learning; seconds)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    study = simulate_lift()
    ev = events(study)
    checks = comparison(study, ev)
    tr, an, robot = study.trajectory, study.analysis, study.robot

    def arm(q):
        return robot.link_points(q)[:, :2]

    reach = float(np.sum(robot.lengths))
    files = []
    shown = frames(study, ev)
    fig5 = figure5(tr, an, shown, arm, reach=reach, payload=robot.payload)
    files += save_figure(fig5, out_dir / "figure5")
    files.append(write_csv(out_dir / "figure5.csv", _figure5_columns(study, shown, reach)))
    files += save_figure(figure6(tr, an, kick_t=ev["kick"]["t"]), out_dir / "figure6")
    files.append(animate_lift(tr, an, arm, out_dir / "lift.gif", reach=reach))
    files.append(write_csv(out_dir / "trajectory.csv", csv_columns(study)))
    prov = dict(study.policy.metadata.get("learning", {}))
    if "command" in prov:  # what was run, not on which machine's folders
        prov["command"] = portable_command(str(prov["command"]))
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
        "all_xdd_inside_polytope": bool(an.inside.all()),
        "min_xdd_margin": float(an.xdd_margin.min()),
        "max_energy_balance_error_J": float(np.abs(tr.energy_error).max()),
        "max_torque_excess": float(
            np.maximum(tr.tau - tr.tau_max, tr.tau_min - tr.tau).max(initial=0.0)
        ),
        "policy": study.policy.to_dict()["policy"],
        "provenance": prov,
        "checks": checks,
    }
    files.append(write_json(out_dir / "summary.json", summary))
    report = section(study, ev, checks, prov)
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
