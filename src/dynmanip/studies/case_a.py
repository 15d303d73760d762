"""Case study A of the paper: increasing velocity (Section III-A, Figures 1 and 2).

The planar three-link arm at q = [pi/2, -pi/2, -pi/2] with qd = w [1, 1, 1],
w from 0 to 4 rad/s.  We print every number the paper gives for w = 1 beside
ours, check its claims about Figure 2 from our sweep, and say where the
printed values differ from the physics.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..analysis import CapabilityAnalysis, VelocitySweep, analyze, velocity_sweep
from ..plotting import figure1, figure2
from ..report import (
    Check,
    StudyResult,
    checks_table,
    save_figure,
    to_jsonable,
    write_csv,
    write_json,
)
from ..robot import Robot, chiacchio3
from .paper import (
    CASE_A_OMEGA_MAX,
    CASE_A_PRINTED,
    CASE_A_Q,
    CASE_A_QD_DIRECTION,
    PAPER_BETA,
    PAPER_BETA_ROUNDING,
    PRINTED_ROUNDING,
)

__all__ = ["SWEEP_POINTS", "refine_exit", "run", "sweep"]

SWEEP_POINTS = 401


def sweep(robot: Robot | None = None, num: int = SWEEP_POINTS) -> VelocitySweep:
    """The velocity sweep of Figure 2 (w from 0 to 4 rad/s, ``num`` points)."""
    robot = chiacchio3() if robot is None else robot
    omega = np.linspace(0.0, CASE_A_OMEGA_MAX, num)
    return velocity_sweep(robot, CASE_A_Q, CASE_A_QD_DIRECTION, omega)


def _vec(a) -> str:
    a = np.asarray(a, dtype=float)
    a = np.where(np.abs(a) < 5e-13, 0.0, a)
    if a.ndim == 2:
        return "[" + "; ".join(" ".join(f"{v:.3f}" for v in row) for row in a) + "]"
    return "[" + " ".join(f"{v:.3f}" for v in a) + "]"


def _value_checks(r981: CapabilityAnalysis, r982: CapabilityAnalysis) -> list[Check]:
    t = r981.terms
    robot_gravity = 9.81
    tol = PRINTED_ROUNDING + 1e-9
    checks = []

    def close(label, paper, ours, note="", tolerance=tol, tol_text=None, reason=""):
        ok = bool(np.all(np.abs(np.asarray(paper) - np.asarray(ours)) <= tolerance))
        checks.append(
            Check(
                claim=label,
                paper=_vec(paper),
                ours=_vec(ours),
                tolerance=tol_text or f"{PRINTED_ROUNDING:g} (printed rounding)",
                passed=ok,
                note=note,
                reason=reason if not ok else "",
            )
        )

    close("M", CASE_A_PRINTED["M"], t.M)
    close("C", CASE_A_PRINTED["C"], t.C)
    g_from_G = CASE_A_PRINTED["G"][:2].mean() / (t.G[0] / robot_gravity)
    close(
        "G",
        CASE_A_PRINTED["G"],
        t.G,
        note=(
            "With link 1 vertical G1 = G2 exactly (= 1.28 g N m here), so the printed pair "
            "12.569/12.570 cannot both be correctly rounded; their midpoint 12.5695 means "
            f"g = {g_from_G:.4f} m/s^2, not 9.81.  With g = 9.82 we get "
            f"{_vec(r982.terms.G)}."
        ),
        reason=(
            f"the printed G implies g = {g_from_G:.2f} m/s^2; we use 9.81 "
            f"({abs(CASE_A_PRINTED['G'][0] / t.G[0] - 1):.1%} apart), which changes no conclusion."
        ),
    )
    close("J", CASE_A_PRINTED["J"], t.J)
    jqd = t.J @ t.qd
    close(
        "vector printed as 'J qd' vs our J_dot qd",
        CASE_A_PRINTED["Jqd_label"],
        t.jdot_qdot,
        note=(
            f"The paper labels this vector J qd, but J qd = {_vec(jqd)} m/s; the printed "
            "[-3.200 3.500] is J_dot qd (m/s^2), the term Eq. (6) needs, and it reproduces the "
            "printed x_vel.  The label is a typo."
        ),
    )
    close("x_vel", CASE_A_PRINTED["x_vel"], r981.x_vel)
    implied_g = 9.81 * CASE_A_PRINTED["x_grav"][1] / r981.x_grav[1]
    from_paper_G = -(t.J @ np.linalg.solve(t.M, CASE_A_PRINTED["G"]))
    close(
        "x_grav",
        CASE_A_PRINTED["x_grav"],
        r981.x_grav,
        note=(
            f"The printed -12.400 implies g = {implied_g:.4f} m/s^2, consistent neither with 9.81 "
            f"(-{abs(r981.x_grav[1]):.3f}) nor with the g = 9.82 the printed G implies "
            f"(-{abs(r982.x_grav[1]):.3f}); computing -J M^-1 G from the paper's own printed M, "
            f"J, G gives {_vec(from_paper_G)}.  The paper's x_grav is off by about 0.04 % from "
            "its own G; we do not know which intermediate rounding produced it."
        ),
        reason=(
            f"the printed value implies g = {implied_g:.3f} m/s^2, neither our 9.81 nor the "
            f"9.82 of the printed G ({abs(CASE_A_PRINTED['x_grav'][1] / r981.x_grav[1] - 1):.2%}"
            " from ours): an intermediate rounding in the paper."
        ),
    )
    return checks


def _radius_at(robot: Robot, omega: float) -> tuple[float, float]:
    res = analyze(robot, CASE_A_Q, omega * CASE_A_QD_DIRECTION)
    return res.radius, res.margin


def _refine_peak(robot: Robot, data: VelocitySweep, peak: int) -> tuple[float, float]:
    """The maximum of r* to 1e-9 rad/s, searched between the grid neighbours of its peak."""
    from scipy.optimize import minimize_scalar

    lo = data.omega[max(peak - 1, 0)]
    hi = data.omega[min(peak + 1, data.omega.size - 1)]
    best = minimize_scalar(
        lambda w: -_radius_at(robot, w)[0], bounds=(lo, hi), method="bounded",
        options={"xatol": 1e-10},
    )  # fmt: skip
    speed = float(best.x * np.linalg.norm(CASE_A_QD_DIRECTION))
    return speed, float(-best.fun)


def refine_exit(robot: Robot, data: VelocitySweep) -> float | None:
    """The first |qd| at which zero acceleration leaves the polytope (Brent root of the margin)."""
    from scipy.optimize import brentq

    outside = np.flatnonzero(data.margin < 0)
    if outside.size == 0:
        return None
    i = int(outside[0])
    w = brentq(lambda w: _radius_at(robot, w)[1], data.omega[i - 1], data.omega[i], xtol=1e-12)
    return float(w * np.linalg.norm(CASE_A_QD_DIRECTION))


def _claim_checks(
    robot: Robot, data: VelocitySweep, r981: CapabilityAnalysis
) -> tuple[list[Check], dict]:
    checks = []
    nv, ng = np.linalg.norm(r981.x_vel), np.linalg.norm(r981.x_grav)
    checks.append(
        Check(
            "|x_grav| > 3 |x_vel| at w = 1",
            "more than three times",
            f"{ng / nv:.2f} times",
            "ratio > 3",
            bool(ng / nv > 3),
        )
    )
    inner = float(r981.x_vel @ r981.x_grav)
    checks.append(
        Check("x_vel . x_grav < 0", "negative", f"{inner:.2f} (m/s^2)^2", "< 0", inner < 0)
    )
    beta = data.beta
    ratios = np.linalg.norm(data.x_vel[1:], axis=1) / data.speed[1:] ** 2
    checks.append(
        Check(
            "empirical beta of Eq. (19)",
            f"{PAPER_BETA:.2f}",
            f"{beta:.4f}",
            f"{PAPER_BETA_ROUNDING:g} (printed rounding)",
            bool(abs(beta - PAPER_BETA) <= PAPER_BETA_ROUNDING),
        )
    )
    spread = float(ratios.max() - ratios.min())
    checks.append(
        Check(
            "|x_vel| grows quadratically (|x_vel| / |qd|^2 constant)",
            "holds with equality",
            f"spread of the ratio over the sweep {spread:.1e}",
            "1e-9",
            spread <= 1e-9,
        )
    )
    peak = int(np.argmax(data.radius))
    rising = bool(np.all(np.diff(data.radius[: peak + 1]) > 0))
    positive = data.radius > 0
    last_pos = int(np.flatnonzero(positive)[-1])
    falling = bool(np.all(np.diff(data.radius[peak : last_pos + 1]) < 0))
    peak_speed, peak_radius = _refine_peak(robot, data, peak)
    checks.append(
        Check(
            "r* rises while |qd| < 3, then falls",
            "peak at |qd| = 3",
            f"rises to |qd| = {peak_speed:.3f} (r* = {peak_radius:.2f}), then falls",
            "peak within 3 +- 0.5 (the paper gives a whole number), monotone on both sides",
            bool(abs(peak_speed - 3.0) <= 0.5 and rising and falling),
        )
    )
    exit_speed = refine_exit(robot, data)
    checks.append(
        Check(
            "the polytope finally stops enclosing the end-effector",
            "yes, before |qd| = 4 sqrt(3)",
            "never"
            if exit_speed is None
            else f"from |qd| = {exit_speed:.3f} (w = {exit_speed / np.sqrt(3):.3f} rad/s)",
            "margin < 0 within the sweep",
            exit_speed is not None,
        )
    )
    facts = {
        "radius_at_rest": float(data.radius[0]),
        "radius_peak": peak_radius,
        "speed_at_radius_peak": peak_speed,
        "speed_polytope_leaves_end_effector": exit_speed,
        "beta_empirical": beta,
        "grav_over_vel_at_w1": float(ng / nv),
    }
    return checks, facts


def run(out_dir: Path) -> StudyResult:
    """Reproduce case study A into ``out_dir``; returns the report section and checks."""
    out_dir = Path(out_dir)
    robot = chiacchio3()
    r981 = analyze(robot, CASE_A_Q, CASE_A_QD_DIRECTION)
    r982 = analyze(chiacchio3(gravity=9.82), CASE_A_Q, CASE_A_QD_DIRECTION)
    data = sweep(robot)
    files: list[Path] = []

    files += save_figure(figure1(r981, robot.link_points(CASE_A_Q)[:, :2]), out_dir / "figure1")
    P = r981.polytope
    write_csv(
        out_dir / "figure1_polytope.csv",
        {"vertex_x": P.vertices[:, 0], "vertex_y": P.vertices[:, 1]},
    )
    files.append(out_dir / "figure1_polytope.csv")
    files.append(write_json(out_dir / "figure1.json", r981.to_dict()))

    files += save_figure(figure2(data, mark_speed=float(np.sqrt(3))), out_dir / "figure2")
    files.append(
        write_csv(
            out_dir / "figure2.csv",
            {
                "omega": data.omega,
                "speed": data.speed,
                "radius": data.radius,
                "margin": data.margin,
                "x_vel_norm": np.linalg.norm(data.x_vel, axis=1),
                "x_grav_norm": np.linalg.norm(data.x_grav, axis=1),
                "x_vel_x": data.x_vel[:, 0],
                "x_vel_y": data.x_vel[:, 1],
                "x_grav_x": data.x_grav[:, 0],
                "x_grav_y": data.x_grav[:, 1],
            },
        )
    )

    value_checks = _value_checks(r981, r982)
    claim_checks, facts = _claim_checks(robot, data, r981)
    checks = value_checks + claim_checks
    summary = {
        "q": CASE_A_Q,
        "qd": CASE_A_QD_DIRECTION,
        "gravity": robot.gravity,
        "at_w1": r981.to_dict(),
        "sweep": facts,
        "checks": checks,
    }
    files.append(write_json(out_dir / "summary.json", summary))
    report = _report(r981, facts, value_checks, claim_checks)
    (out_dir / "report.md").write_text(report)
    files.append(out_dir / "report.md")
    return StudyResult(
        name="case-a",
        title="Increasing velocity",
        out_dir=out_dir,
        summary=to_jsonable(summary),
        report=report,
        checks=checks,
        files=files,
    )


def _report(r: CapabilityAnalysis, facts: dict, values: list[Check], claims: list[Check]) -> str:
    radii = r.ellipsoid.radii
    return f"""## Case study A: increasing velocity (Figures 1 and 2)

The paper's planar three-link arm (lengths 1.0/0.8/0.5 m, masses 4.0/2.0/0.6 kg, uniform rods,
L = diag(100, 30, 4) N m) at q = [pi/2, -pi/2, -pi/2] with qd = w [1, 1, 1], g = 9.81 m/s^2
unless stated.  Files: `figure1.png/.svg` (data: `figure1.json`, `figure1_polytope.csv`),
`figure2.png/.svg` (data: `figure2.csv`), `summary.json`.

![Figure 1: the polytope and the ellipsoids at w = 1](figure1.png)

*Figure 1 (paper's caption): the polytope (light gray) and its ellipsoid (white cut-out),
corrected for gravity and velocity; superimposed, the ellipsoid corrected for gravity only
(dark gray).  Circles: the end-effector (black), the polytope's centroid (white), the centre of
the gravity-only ellipsoid (gray).  Accelerations are drawn at 0.02 m per m/s^2 from the
end-effector; the top and right axes read them in m/s^2.*

![Figure 2: r*, |x_vel| and |x_grav| against |qd|](figure2.png)

*Figure 2: the acceleration radius r\\* (gray), |x_grav| (light) and |x_vel| (heavy) against
|qd| for qd = w [1, 1, 1]; the arrow marks w = 1, the state of Figure 1.*

### The printed values at w = 1

{checks_table(values)}

### The claims about Figures 1 and 2

{checks_table(claims)}

At rest the acceleration radius is r* = {facts["radius_at_rest"]:.2f} m/s^2.  At w = 1 the weighted
ellipsoid has radii {radii[0]:.2f} and {radii[1]:.2f} m/s^2, so the velocity offset
|x_vel| = {np.linalg.norm(r.x_vel):.2f} m/s^2 is small beside the ellipsoid, as the paper's
"small offset between the ellipsoids" in Figure 1 says.  Along the sweep (401 speeds, then
refined: a bounded scalar search for the peak, a Brent root for the exit) r* peaks at
{facts["radius_peak"]:.2f} m/s^2 when |qd| = {facts["speed_at_radius_peak"]:.3f} rad/s and the
end-effector leaves the polytope (r* = 0, negative margin) from
|qd| = {facts["speed_polytope_leaves_end_effector"]:.3f} rad/s.

**Where we differ from the paper, and why.** Everything that does not involve gravity agrees to
the printed digits.  The vector the paper prints as "J qd" is J_dot qd (the term of Eq. (6)); the
true J qd is [0.5, 1.6] m/s.  The printed G corresponds to g = 9.82 m/s^2 rather than 9.81, and the
printed x_grav corresponds to neither exactly (see the notes under the table); we keep g = 9.81,
so these two rows disagree with the printed digits by 0.1 % and 0.07 %, which changes none of the
paper's conclusions.
"""
