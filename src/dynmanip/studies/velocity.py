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
3. the same along case C's lift trajectory (:func:`dynmanip.studies.case_c.shipped_lift`).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..capability import empirical_beta
from ..plotting import (
    bias_set_study_figure,
    robust_radius_along_figure,
    robust_radius_sweep_figure,
)
from ..report import Check, StudyResult, checks_table, save_figure, write_csv, write_json
from ..robot import chiacchio3
from ..states import States
from ..velocity_map import (
    RobustnessAlongStates,
    robust_polygon,
    robustness_along,
    velocity_analysis,
    x_vel_from_hessians,
)
from .paper import CASE_A_Q, CASE_A_QD_DIRECTION, PAPER_BETA

__all__ = ["SEED", "run"]

SEED = 20240601
"""Seed of the random unit velocities that check beta."""

SAMPLES = 100_000
FRACTION = 0.5
CASE_C_MAX_STATES = 2000
MOTOR_NO_LOAD_SPEED = 4.0
"""No-load speed (rad/s) of the motor torque-speed lines of the with-motors comparison."""


def _figure_bias_set(robot, va, out: Path, files: list, speed_a: float) -> None:
    arm = robot.link_points(va.q)[:, :2]
    files += save_figure(
        bias_set_study_figure(va, arm, speed_a, PAPER_BETA), out / "velocity_bias_set"
    )
    rob = va.robustness
    S1 = va.bias_set(1.0)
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
                    "robust_at_safe_speed": robust_polygon(rob, rob.safe_speed),
                    "qd111": P0.vertices + x_vel_from_hessians(va.H, CASE_A_QD_DIRECTION),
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
    rob = va.robustness
    v = np.linspace(0, max(float(sweep.speed.max()), 1.1 * rob.zero_speed), 400)
    files += save_figure(robust_radius_sweep_figure(va, sweep, v), out / "robust_radius_case_a")
    columns = {"omega": sweep.speed / math.sqrt(3), **sweep.columns()}
    files.append(write_csv(out / "robust_radius_case_a.csv", columns))
    files.append(
        write_csv(
            out / "robust_radius_curve.csv",
            {"speed": v, "robust_radius": rob.radius(v), "radius_at_speed": rob.radius_at_speed(v)},
        )
    )


def _figure_case_c(states: States, res: RobustnessAlongStates, out: Path, files: list):
    files += save_figure(robust_radius_along_figure(states.t, res), out / "robust_radius_case_c")
    files.append(write_csv(out / "robust_radius_case_c.csv", {"t": states.t, **res.columns()}))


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
    x_vel_direct = robot.batch_terms(np.tile(CASE_A_Q, (len(omega), 1)), QD).x_vel  # Eq. (6)
    beta_sweep = empirical_beta(x_vel_direct, QD)
    quad_error = float(np.abs(x_vel_from_hessians(va.H, QD) - x_vel_direct).max())
    rng = np.random.default_rng(SEED)
    U = rng.normal(size=(SAMPLES, 3))
    U /= np.linalg.norm(U, axis=1, keepdims=True)
    sampled = float(np.linalg.norm(x_vel_from_hessians(va.H, U), axis=1).max())
    speed_a = math.sqrt(3.0)

    _figure_bias_set(robot, va, out, files, speed_a)
    _figure_sweep(va, sweep, out, files)

    # case C's lift: the shipped policy, simulated
    from .case_c import shipped_lift

    lift_robot, lift = shipped_lift()
    states = lift.at_most(CASE_C_MAX_STATES)
    res_c = robustness_along(lift_robot, states.q, states.qd, fraction=FRACTION)
    _figure_case_c(states, res_c, out, files)
    case_c = {
        "available": True,
        "source": "the shipped policy's lift (dynmanip.studies.case_c.shipped_lift)",
        "states": len(states),
        "stride": int(np.ceil(len(lift) / CASE_C_MAX_STATES)),
        "violations": res_c.violations(),
        "min_margin": float(res_c.margin.min()),
        "max_speed": float(res_c.speed.max()),
        "fraction_of_time_above_safe_speed": float((res_c.speed > res_c.safe_speed).mean()),
        "fraction_of_time_above_zero_speed": float((res_c.speed > res_c.zero_speed).mean()),
    }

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
    checks.append(
        Check(
            "actual r* never below the robust bound along case C's lift (new)",
            "-",
            f"{res_c.violations()} violations over {len(res_c.speed)} states",
            "0 violations",
            res_c.violations() == 0,
        )
    )

    # real motors (docs/actuators.md): the same bound with torque-speed lines on every joint
    motors = velocity_analysis(
        robot.with_actuators(no_load_speed=MOTOR_NO_LOAD_SPEED), CASE_A_Q, fraction=FRACTION
    ).robustness_actuators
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
        "motors": {
            "no_load_speed": MOTOR_NO_LOAD_SPEED,
            "safe_speed": motors.safe_speed,
            "zero_speed": motors.zero_speed,
            "empty_speed": motors.empty_speed,
        },
        "checks": checks,
    }
    files.append(write_json(out / "summary.json", summary))
    report = _report(va, beta_sweep, sampled, sweep, case_c, checks, zero_actual, motors)
    (out / "report.md").write_text(report)
    files.append(out / "report.md")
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
    from .case_a import refine_exit, sweep

    if not np.any(np.asarray(radius) <= 0.0):
        return None
    return refine_exit(chiacchio3(), sweep())


def _report(va, beta_sweep, sampled, sweep, case_c, checks, zero_actual, motors) -> str:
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
        f"- With real motors -- a torque-speed line of no-load speed {MOTOR_NO_LOAD_SPEED:g} "
        "rad/s on every joint (`docs/actuators.md`) -- the box shrinks as the joints move and "
        f"the certified bound gives a safe speed of {motors.safe_speed:.3f} rad/s and a zero "
        f"speed of {motors.zero_speed:.3f} rad/s, against {rob.safe_speed:.3f} and "
        f"{rob.zero_speed:.3f} with the paper's ideal actuators.",
        "",
        "![the velocity-bias set at case A's configuration](velocity_bias_set.png)",
        "",
        "*(a) The paper's Fig. 1 view: the polytope at rest drawn on the end-effector (light "
        "grey), the polytope at q̇ = [1, 1, 1] (blue outline) and, in red, every place its "
        "centre can be moved to by some ‖q̇‖ ≤ √3 -- a few m/s², so the inset zooms on it; "
        "the dark grey polytope holds the accelerations available whatever that velocity, the "
        "dotted circle is the robust ball r*(q, √3), the dashed line the envelope of all the "
        "polytopes.  (b) The same in acceleration coordinates at the safe speed.  (c) The "
        "velocity-bias set {ẍ_vel : ‖q̇‖ ≤ 1}, the velocity analogue of the manipulability "
        "ellipsoid (it is convex for planar tasks), with the tight β and the paper's 1.28.  "
        "Data: `velocity_bias_set.csv`, `velocity_polytopes.csv`.*",
        "",
        "![robust radius along case A's sweep](robust_radius_case_a.png)",
        "",
        "*A priori meets a posteriori: the velocity-robust radius (black) against the actual "
        "r* along case A's sweep q̇ = ω[1, 1, 1] (blue).  The actual value never falls below "
        f"the bound ({sweep.violations()} violations in {len(sweep.speed)} states).  Data: "
        "`robust_radius_case_a.csv`, `robust_radius_curve.csv`.*",
        "",
    ]
    lines += [
        f"Along case C's lift ({case_c['states']} states from {case_c['source']}) the "
        f"bound also holds ({case_c['violations']} violations); the arm moves faster than "
        f"the safe speed during {case_c['fraction_of_time_above_safe_speed']:.0%} of the "
        "states and faster than the zero speed -- where no velocity-independent guarantee "
        f"is left -- during {case_c['fraction_of_time_above_zero_speed']:.0%}.",
        "",
        "![robust radius along case C's lift](robust_radius_case_c.png)",
        "",
        "*Along case C's lift: (top) the actual r* (blue) and the a priori bounds at the current "
        "speed (black); (bottom) the joint speed against the safe and zero speeds of the current "
        "configuration.  Data: `robust_radius_case_c.csv`.*",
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
