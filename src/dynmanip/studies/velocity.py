"""Beyond the paper: the velocity-bias map, at case A's configuration and along case C's lift.

The paper asks for "an analogue of the manipulability ellipsoid -- one that
describes the way arbitrary joint-space velocities are mapped to
displacements of the acceleration polytope" and suggests Eq. (19) as the
basis of "a velocity threshold, below which velocity effects can be safely
ignored".  This study shows the answer of :mod:`dynmanip.velocity_map` on
the paper's arm:

1. at case A's configuration q = [pi/2, -pi/2, -pi/2]: the exact H_k, the
   tight beta of Eq. (19) against the paper's empirical 1.28 along
   qd ~ [1, 1, 1], and the velocity-bias set beside the polytope;
2. a priori meets a posteriori: along case A's sweep qd = w [1, 1, 1],
   w in [0, 4], the velocity-robust radius r*(q, |qd|) against the actual r*;
3. the same along case C's lift trajectory, when the case-C study provides it
   (see :func:`case_c_states` for the contract).
"""

from __future__ import annotations

import importlib
import importlib.util
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..capability import empirical_beta
from ..report import Check, StudyResult, checks_table, save_figure, write_csv, write_json
from ..robot import chiacchio3
from ..velocity_map import (
    RobustnessAlongStates,
    plot_robust_radius,
    plot_velocity_bias_set,
    plot_velocity_manipulability,
    robust_polygon,
    robustness_along,
    velocity_analysis,
    x_vel_from_hessians,
)

__all__ = ["run", "case_c_states", "TrajectoryStates", "CASE_A_Q", "PAPER_BETA", "SEED"]

CASE_A_Q = np.array([np.pi / 2, -np.pi / 2, -np.pi / 2])
"""Case A's configuration (the paper's Fig. 1)."""

PAPER_BETA = 1.28
"""The paper's empirical constant of Eq. (19) along qd ~ [1, 1, 1] (Section III-A)."""

SEED = 20240601
"""Seed of the random unit velocities that check beta."""

SAMPLES = 100_000
FRACTION = 0.5
CASE_C_MAX_STATES = 2000
CASE_C_MODULE = "dynmanip.studies.case_c"


@dataclass(frozen=True)
class TrajectoryStates:
    """A sequence of states (Q, QD) of a robot, e.g. case C's lift.

    Attributes
    ----------
    robot : Robot
    q, qd : (T, n) ndarray
        Joint positions and velocities.
    t : (T,) ndarray
        Times in s (or the state index when the source gives none).
    source : str
        Where the states came from, for the report.
    """

    robot: object
    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    t: NDArray[np.float64]
    source: str


def case_c_states() -> tuple[TrajectoryStates | None, str]:
    """Case C's lift trajectory through a small hook, or ``None`` and the reason.

    The contract with the case-C study (module ``dynmanip.studies.case_c``):
    a function ``simulate_shipped_policy()`` returning an object with arrays
    ``.q`` and ``.qd`` of shape (T, n), optionally ``.t`` (T,), and the robot
    either as ``.robot`` or from a module function ``case_c_robot()``
    (fallback: ``chiacchio3(payload=6.5)``, the paper's set-up, noted in the
    source string).  A module that is missing, has no such function, or whose
    shipped policy file is not there yet (``FileNotFoundError``) makes this
    return ``None``; any other error propagates.
    """
    if importlib.util.find_spec(CASE_C_MODULE) is None:
        return None, f"module {CASE_C_MODULE} is not available in this build"
    module = importlib.import_module(CASE_C_MODULE)
    simulate = getattr(module, "simulate_shipped_policy", None)
    if simulate is None:
        return None, f"{CASE_C_MODULE} provides no simulate_shipped_policy()"
    try:
        traj = simulate()
    except FileNotFoundError as exc:
        return None, f"case C's shipped policy is not available: {exc}"
    robot = getattr(traj, "robot", None)
    source = f"{CASE_C_MODULE}.simulate_shipped_policy()"
    if robot is None and hasattr(module, "case_c_robot"):
        robot = module.case_c_robot()
    if robot is None:
        robot = chiacchio3(payload=6.5)
        source += " with chiacchio3(payload=6.5) assumed (no robot given)"
    Q = np.asarray(traj.q, dtype=float)
    QD = np.asarray(traj.qd, dtype=float)
    t = getattr(traj, "t", None)
    t = np.arange(len(Q), dtype=float) if t is None else np.asarray(t, dtype=float)
    return TrajectoryStates(robot, Q, QD, t, source), ""


# ------------------------------------------------------------------------ figures
def _figure_bias_set(robot, va, out: Path, files: list, speed_a: float) -> None:
    import matplotlib.pyplot as plt

    from ..plotting import plot_point, plot_vector

    rob, b = va.robustness, va.map.beta
    fig = plt.figure(figsize=(17, 6))
    grid = fig.add_gridspec(1, 3, width_ratios=[1.1, 1.0, 0.9], wspace=0.28)

    # (a) the paper's Fig. 1 view: arm, polytope at rest, centre positions at |qd| <= |[1,1,1]|
    ax = fig.add_subplot(grid[0])
    ax.set_aspect("equal")
    scale = 0.01
    pts = robot.link_points(va.q)[:, :2]
    plot_velocity_manipulability(
        va, speed_a, ax, arm_points=pts, scale=scale, qd=np.ones(3), num=360
    )
    ax.set_title(f"(a) at the end-effector, |qd| <= {speed_a:.3g} rad/s (= |[1, 1, 1]|)")
    ax.set_xlabel("x (m); accelerations drawn at 0.01 m per m/s$^2$")
    ax.set_ylabel("y (m)")

    # (b) acceleration coordinates at the safe speed
    ax = fig.add_subplot(grid[1])
    ax.set_aspect("equal")
    vs = rob.safe_speed
    plot_velocity_manipulability(va, vs, ax, num=360)
    ax.set_title(f"(b) at the safe speed |qd| <= {vs:.3g} rad/s: r* = {rob.radius(vs):.3g} m/s$^2$")
    ax.set_xlabel("x acceleration (m/s$^2$)")
    ax.set_ylabel("y acceleration (m/s$^2$)")

    # (c) the unit-speed velocity-bias set: the "velocity manipulability" shape
    ax = fig.add_subplot(grid[2])
    ax.set_aspect("equal")
    S1 = va.bias_set(1.0)
    plot_velocity_bias_set(S1, ax, label="{x_vel(qd) : |qd| <= 1}")
    t = np.linspace(0, 2 * np.pi, 361)
    circle = np.column_stack([np.cos(t), np.sin(t)])
    ax.plot(*(b.beta * circle).T, ":", color="k", lw=1, label="|x_vel| = tight beta")
    ax.plot(*(PAPER_BETA * circle).T, "--", color="0.5", lw=0.8, label="|x_vel| = 1.28 (paper)")
    x111 = x_vel_from_hessians(va.H, np.ones(3) / np.sqrt(3))
    plot_vector(np.zeros(2), b.beta * b.direction, ax, color="k")
    plot_point(b.beta * b.direction, ax, facecolor="white", label="max |x_vel| (tight beta)")
    plot_point(x111, ax, facecolor="tab:blue", edgecolor="tab:blue", size=5, label="qd ~ [1,1,1]")
    plot_point(np.zeros(2), ax, size=5)
    ax.set_title(f"(c) velocity-bias set at unit speed; beta = {b.beta:.4f}")
    ax.set_xlabel("x acceleration (m/s$^2$ per (rad/s)$^2$)")
    ax.set_ylabel("y acceleration (m/s$^2$ per (rad/s)$^2$)")
    for a in fig.axes:
        a.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2, fontsize=8)
    files += save_figure(fig, out / "velocity_bias_set")

    P0 = va.polytope
    files.append(
        write_csv(
            out / "velocity_bias_set.csv",
            {
                "direction_x": S1.directions[:, 0],
                "direction_y": S1.directions[:, 1],
                "support": S1.support,
                "boundary_x": S1.boundary[:, 0],
                "boundary_y": S1.boundary[:, 1],
            },
        )
    )
    files.append(
        write_csv(
            out / "velocity_polytopes.csv",
            _polygon_columns(
                {
                    "stationary": P0.vertices,
                    "robust_at_qd111": robust_polygon(rob, speed_a),
                    "robust_at_safe_speed": robust_polygon(rob, vs),
                    "qd111": P0.vertices + x_vel_from_hessians(va.H, np.ones(3)),
                }
            ),
        )
    )


def _polygon_columns(polys: dict) -> dict:
    """Long-format columns (polygon, vertex, x, y) for several polygons."""
    cols = {"polygon": [], "vertex": [], "x": [], "y": []}
    for name, verts in polys.items():
        for k, (x, y) in enumerate(np.asarray(verts)):
            cols["polygon"].append(name)
            cols["vertex"].append(k)
            cols["x"].append(float(x))
            cols["y"].append(float(y))
    return cols


def _figure_sweep(va, sweep: RobustnessAlongStates, out: Path, files: list) -> None:
    import matplotlib.pyplot as plt

    rob = va.robustness
    fig, ax = plt.subplots(figsize=(8, 5))
    vmax = max(float(sweep.speed.max()), 1.1 * rob.zero_speed)
    plot_robust_radius(rob, ax, max_speed=vmax, label="a priori: robust r*(q, v), any |qd| <= v")
    v = np.linspace(0, vmax, 400)
    ax.plot(v, rob.radius_at_speed(v), "k--", lw=0.8, label="a priori: any |qd| = v")
    actual = "a posteriori: actual r* along qd = w [1, 1, 1]"
    ax.plot(sweep.speed, sweep.actual_radius, "o", ms=3.5, color="tab:blue", label=actual)
    ax.set_title("Case A's configuration: robust radius vs the actual r* along the sweep")
    ax.set_ylim(0.0, 1.08 * max(float(sweep.actual_radius.max()), rob.stationary_radius))
    ax.legend(loc="lower left", fontsize=8)
    files += save_figure(fig, out / "robust_radius_case_a")
    columns = {"omega": sweep.speed / math.sqrt(3), **sweep.columns()}
    files.append(write_csv(out / "robust_radius_case_a.csv", columns))
    files.append(
        write_csv(
            out / "robust_radius_curve.csv",
            {"speed": v, "robust_radius": rob.radius(v), "radius_at_speed": rob.radius_at_speed(v)},
        )
    )


def _figure_case_c(states: TrajectoryStates, res: RobustnessAlongStates, out: Path, files: list):
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    t = states.t
    ax1.plot(t, res.actual_radius, color="tab:blue", lw=1.6, label="a posteriori: actual r*")
    ax1.plot(t, res.robust_radius, color="k", lw=1.2, label="a priori: r*(q, |qd|), any |qd| <= v")
    ax1.plot(t, res.robust_radius_at_speed, color="k", lw=0.8, ls="--", label="a priori: |qd| = v")
    ax1.plot(t, res.stationary_radius, color="0.6", lw=0.8, label="at rest r*(q, 0)")
    ax1.set_ylabel("acceleration radius (m/s$^2$)")
    ax1.set_title("Case C's lift: the robust bound at the current speed vs the actual r*")
    ax1.legend(fontsize=8)
    ax2.plot(t, res.speed, color="tab:blue", lw=1.4, label="|qd|")
    safe = np.where(np.isfinite(res.safe_speed), res.safe_speed, np.nan)
    zero = np.where(np.isfinite(res.zero_speed), res.zero_speed, np.nan)
    ax2.plot(t, safe, color="tab:green", lw=1, label=f"safe speed ({res.fraction:g} r*)")
    ax2.plot(t, zero, color="tab:red", lw=1, label="zero speed")
    ax2.set_xlabel("t (s)")
    ax2.set_ylabel("joint speed (rad/s)")
    ax2.set_ylim(bottom=0.0)
    ax2.legend(fontsize=8)
    files += save_figure(fig, out / "robust_radius_case_c")
    files.append(write_csv(out / "robust_radius_case_c.csv", {"t": t, **res.columns()}))


# --------------------------------------------------------------------------- run
def run(out_dir: Path) -> StudyResult:
    """Write the velocity-map figures, CSVs, summary.json and the report section."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files: list[Path] = []
    robot = chiacchio3()
    va = velocity_analysis(robot, CASE_A_Q, fraction=FRACTION)
    b, rob = va.map.beta, va.robustness

    # beta: exact vs the paper's sweep direction vs random samples
    omega = np.linspace(0.0, 4.0, 81)
    QD = omega[:, None] * np.ones(3)
    sweep = robustness_along(robot, np.tile(CASE_A_Q, (len(omega), 1)), QD, fraction=FRACTION)
    x_vel_direct = np.array(
        [
            -np.linalg.solve(va.M, va.J.T).T @ robot.coriolis(CASE_A_Q, qd)
            + robot.jdot_qdot(CASE_A_Q, qd)
            for qd in QD
        ]
    )
    beta_sweep = empirical_beta(x_vel_direct, QD)
    quad_error = float(np.abs(x_vel_from_hessians(va.H, QD) - x_vel_direct).max())
    rng = np.random.default_rng(SEED)
    U = rng.normal(size=(SAMPLES, 3))
    U /= np.linalg.norm(U, axis=1, keepdims=True)
    sampled = float(np.linalg.norm(x_vel_from_hessians(va.H, U), axis=1).max())
    speed_a = math.sqrt(3.0)

    _figure_bias_set(robot, va, out, files, speed_a)
    _figure_sweep(va, sweep, out, files)

    # case C through the hook
    states, reason = case_c_states()
    case_c: dict = {"available": states is not None}
    res_c = None
    if states is not None:
        stride = max(1, math.ceil(len(states.q) / CASE_C_MAX_STATES))
        pick = slice(None, None, stride)
        sub = TrajectoryStates(
            states.robot, states.q[pick], states.qd[pick], states.t[pick], states.source
        )
        res_c = robustness_along(sub.robot, sub.q, sub.qd, fraction=FRACTION)
        _figure_case_c(sub, res_c, out, files)
        above = res_c.speed > res_c.safe_speed
        case_c.update(
            source=states.source,
            states=len(sub.q),
            stride=stride,
            violations=res_c.violations(),
            min_margin=float(res_c.margin.min()),
            max_speed=float(res_c.speed.max()),
            fraction_of_time_above_safe_speed=float(above.mean()),
            fraction_of_time_above_zero_speed=float((res_c.speed > res_c.zero_speed).mean()),
        )
    else:
        case_c["reason"] = reason

    checks = [
        Check(
            "Eq. (19) constant along qd ~ [1, 1, 1] (empirical)",
            "1.28",
            f"{beta_sweep:.4f}",
            "0.005 (printed rounding)",
            abs(beta_sweep - PAPER_BETA) <= 0.005,
        ),
        Check(
            "tight beta(q) = max of ‖x_vel‖ over unit qd (new)",
            ">= 1.28 (the paper's value is one direction)",
            f"{b.beta:.4f} (certified <= {b.upper:.6f})",
            "must be >= the empirical value",
            b.beta >= beta_sweep,
            note=(
                f"the paper's sweep direction reaches {beta_sweep / b.beta:.1%} of the tight "
                "value; the worst joint velocity is "
                f"qd ~ [{', '.join(f'{x:.3f}' for x in b.qd)}]"
            ),
        ),
        Check(
            f"no random unit qd exceeds tight beta ({SAMPLES} samples, seed {SEED})",
            "-",
            f"best sample {sampled:.4f}",
            "<= beta, and within 1%",
            sampled <= b.beta * (1 + 1e-12) and sampled >= 0.99 * b.beta,
        ),
        Check(
            "x_vel grows quadratically in qd (Fig. 2)",
            "quadratic, as expected",
            f"exactly qd^T H_k qd: max error {quad_error:.1e} m/s^2 over the sweep",
            "1e-10",
            quad_error <= 1e-10,
        ),
        Check(
            "actual r* never below the robust bound along case A's sweep (new)",
            "-",
            f"{sweep.violations()} violations, min margin {sweep.margin.min():.2e} m/s^2",
            "0 violations",
            sweep.violations() == 0,
        ),
    ]
    if res_c is not None:
        checks.append(
            Check(
                "actual r* never below the robust bound along case C's lift (new)",
                "-",
                f"{res_c.violations()} violations over {len(res_c.speed)} states",
                "0 violations",
                res_c.violations() == 0,
            )
        )

    # Refining the zero crossing re-runs case A's sweep: do it once for summary and report.
    # Refining the zero crossing re-runs case A's sweep: do it once for summary and report.
    zero_actual = _first_zero(sweep.speed, sweep.actual_radius)
    summary = {
        "configuration": CASE_A_Q,
        "H": va.H,
        "beta": b.beta,
        "beta_upper": b.upper,
        "beta_qd": b.qd,
        "beta_direction": b.direction,
        "beta_along_111": beta_sweep,
        "paper_beta": PAPER_BETA,
        "samples": SAMPLES,
        "seed": SEED,
        "best_sample": sampled,
        "stationary_radius": rob.stationary_radius,
        "fraction": FRACTION,
        "safe_speed": rob.safe_speed,
        "zero_speed": rob.zero_speed,
        "beta_threshold_safe_speed": math.sqrt((1 - FRACTION) * rob.stationary_radius / b.beta),
        "beta_threshold_zero_speed": math.sqrt(rob.stationary_radius / b.beta),
        "safe_omega_along_111": rob.safe_speed / math.sqrt(3),
        "zero_omega_along_111": rob.zero_speed / math.sqrt(3),
        "sweep": {
            "violations": sweep.violations(),
            "min_margin": float(sweep.margin.min()),
            "actual_zero_speed": zero_actual,
        },
        "case_c": case_c,
        "checks": checks,
    }
    files.append(write_json(out / "summary.json", summary))
    report = _report(va, beta_sweep, sampled, sweep, case_c, checks, zero_actual)
    return StudyResult(
        name="velocity-map",
        title="Beyond the paper: the velocity-bias map",
        out_dir=out,
        summary=summary,
        report=report,
        checks=checks,
        files=files,
    )


def _first_zero(speed, radius) -> float | None:
    """Where the actual r* first reaches 0 along case A's sweep, refined as in case A."""
    from .case_a import _refine_exit, sweep

    if not np.any(np.asarray(radius) <= 0.0):
        return None
    return _refine_exit(chiacchio3(), sweep())


def _report(va, beta_sweep, sampled, sweep, case_c, checks, zero_actual) -> str:
    b, rob = va.map.beta, va.robustness
    Hx, Hy = va.H

    def mat(A):
        A = np.where(np.abs(A) < 5e-13, 0.0, A)  # no "-0.0000" from round-off
        return "[" + "; ".join(" ".join(f"{v:.4f}" for v in row) for row in A) + "]"

    tol = 1e-12 * float(np.abs(va.H).max())
    psd = [bool(np.linalg.eigvalsh(Hk)[0] >= -tol) for Hk in va.H]
    if all(psd):
        sign_note = (
            "Both are positive semidefinite: *every* joint velocity displaces this polytope "
            "into the quadrant x ≥ 0, y ≥ 0, against gravity "
            f"(ẍ_grav = [{_num(va.x_grav[0])}, {_num(va.x_grav[1])}]) -- which is why r* "
            "first grows along case A's sweep."
        )
    else:
        sign_note = "They are indefinite: velocity can push the polytope either way."
    after = zero_actual is not None and zero_actual >= rob.zero_speed

    lines = [
        "## Beyond the paper: the velocity-bias map",
        "",
        "The paper ends on an open question: an analogue of the manipulability ellipsoid that "
        "describes how joint velocities displace the acceleration polytope, and a velocity "
        "threshold below which velocity effects can be ignored (Eq. (19)).  Two exact facts "
        "answer it: ẍ_vel is a quadratic form in q̇, ẍ_vel,k = q̇ᵀ H_k(q) q̇, and the "
        "polytope's shape J M⁻¹ L does not depend on q̇, so velocity only *translates* it.  "
        "(Mathematics and proofs: `docs/velocity-map.md`.)",
        "",
        "At case A's configuration q = [π/2, −π/2, −π/2] (m/s² per (rad/s)²):",
        "",
        f"- H_x = {mat(Hx)}, H_y = {mat(Hy)}.  {sign_note}",
        f"- Tight β = **{b.beta:.4f}** (certified ≤ {b.upper:.6f}), attained at "
        f"q̇ ∝ [{', '.join(f'{x:.3f}' for x in b.qd)}]; the paper's 1.28 is the value along "
        f"its sweep direction q̇ ∝ [1, 1, 1] (ours {beta_sweep:.4f}, "
        f"{beta_sweep / b.beta:.1%} of the tight value).  The best of {SAMPLES} seeded random "
        f"unit velocities reaches {sampled:.4f}.",
        f"- Stationary radius r*(q, 0) = {rob.stationary_radius:.3f} m/s²; the velocity-robust "
        "radius r*(q, v) -- the largest ball around ẍ = 0 inside the polytope for *every* "
        f"‖q̇‖ ≤ v -- keeps that value up to v = {_knee(rob):.3f} rad/s, then falls.  "
        f"**Safe speed** (r* ≥ {rob.fraction:g} r*(q, 0)): {rob.safe_speed:.3f} rad/s "
        f"(ω = {rob.safe_speed / math.sqrt(3):.3f} along [1, 1, 1]); **zero speed**: "
        f"{rob.zero_speed:.3f} rad/s (ω = {rob.zero_speed / math.sqrt(3):.3f}).  Along the "
        "paper's sweep the actual r* first vanishes at "
        + (f"‖q̇‖ = {zero_actual:.2f} rad/s" if zero_actual is not None else "(none)")
        + (", beyond the worst-case zero speed, as it must." if after else "."),
        "- Eq. (19) alone gives a threshold too: ‖ẍ_vel‖ ≤ β‖q̇‖² moves the polytope by at most "
        "β v², so r*(q, v) ≥ r*(q, 0) − β v².  With the tight β that guarantees half the radius "
        f"up to {math.sqrt((1 - rob.fraction) * rob.stationary_radius / b.beta):.3f} rad/s and "
        f"some radius up to {math.sqrt(rob.stationary_radius / b.beta):.3f} rad/s -- "
        "conservative by a factor "
        f"{rob.safe_speed / math.sqrt((1 - rob.fraction) * rob.stationary_radius / b.beta):.2f} "
        "against the exact facet-wise safe speed, because it ignores *which way* velocity "
        "pushes each facet.",
        "",
        "![velocity-bias set](velocity_bias_set.png)",
        "",
        "*(a) The paper's Fig. 1 view: the polytope at rest on the end-effector, the polytope at "
        "q̇ = [1, 1, 1] (blue outline) and, in red, every place its centre can be moved to by "
        "some ‖q̇‖ ≤ √3; the dark grey polytope holds the accelerations available whatever "
        "that velocity, the dotted circle is r*(q, √3).  (b) The same at the safe speed.  "
        "(c) The velocity-bias set {ẍ_vel : ‖q̇‖ ≤ 1}, the velocity analogue of the "
        "manipulability ellipsoid; it is convex for planar tasks.*",
        "",
        "![robust radius](robust_radius_case_a.png)",
        "",
        "*A priori meets a posteriori: the velocity-robust radius (black) against the actual "
        "r* along case A's sweep q̇ = ω[1, 1, 1] (blue).  The actual value never falls below "
        f"the bound ({sweep.violations()} violations in {len(sweep.speed)} states).*",
        "",
    ]
    if case_c["available"]:
        lines += [
            f"Along case C's lift ({case_c['states']} states from {case_c['source']}) the "
            f"bound also holds ({case_c['violations']} violations); the arm moves faster than "
            f"the safe speed during {case_c['fraction_of_time_above_safe_speed']:.0%} of the "
            "states and faster than the zero speed -- where no velocity-independent guarantee "
            f"is left -- during {case_c['fraction_of_time_above_zero_speed']:.0%}.",
            "",
            "![case C](robust_radius_case_c.png)",
            "",
        ]
    else:
        lines += [
            f"Case C's lift trajectory is not included in this build: {case_c['reason']}.  "
            "The study picks it up automatically once `dynmanip.studies.case_c` provides "
            "`simulate_shipped_policy()` (see `dynmanip.studies.velocity.case_c_states`).",
            "",
        ]
    lines += [checks_table(checks), ""]
    return "\n".join(lines)


def _knee(rob) -> float:
    """Largest v with r*(q, v) = r*(q, 0): where the first inward-moving facet binds."""
    return rob.safe_speed_for(1.0)


def _num(x: float) -> str:
    """``x`` to 3 decimals without a spurious minus sign on round-off zeros."""
    return f"{0.0 if abs(x) < 5e-13 else x:.3f}"
