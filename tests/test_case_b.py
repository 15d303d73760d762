"""Tests of case study B (Section III-B, Figs. 3 and 4): outputs, the paper's claims, plots."""

from __future__ import annotations

import csv
import importlib
import json

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402

from dynmanip.analysis import analyze  # noqa: E402
from dynmanip.plotting import plot_capability_sweep, plot_posture_panel  # noqa: E402
from dynmanip.robot import chiacchio3  # noqa: E402
from dynmanip.studies import (
    CASES,  # noqa: E402
    case_b,  # noqa: E402
)

SUMMARY_KEYS = (
    "static_best_q",
    "static_best_accel",
    "moving_best_q",
    "moving_best_accel",
    "moving_at_static_best",
    "static_at_moving_best",
)


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    return case_b.run(tmp_path_factory.mktemp("case-b"))


def test_registered():
    assert CASES["case-b"] == "case_b"
    module = importlib.import_module(f"dynmanip.studies.{CASES['case-b']}")
    assert callable(module.run)


def test_files_written(result):
    out = result.out_dir
    for name in (
        "figure3.png",
        "figure3.svg",
        "figure3.csv",
        "figure4.png",
        "figure4.svg",
        "figure4.csv",
        "other_branch.csv",
        "summary.json",
        "report.md",
    ):
        assert (out / name).is_file(), name
        assert (out / name).stat().st_size > 0
    assert all(p.exists() for p in result.files)


def test_summary_keys_and_values(result):
    summary = json.loads((result.out_dir / "summary.json").read_text())
    for key in SUMMARY_KEYS:
        assert key in summary
    assert len(summary["static_best_q"]) == 3 and len(summary["moving_best_q"]) == 3
    assert summary["ratio"] == pytest.approx(
        summary["moving_best_accel"] / summary["static_best_accel"]
    )
    assert summary["branch"].startswith("q3 < 0")
    lo, hi = summary["q1_range"]
    assert lo == pytest.approx(0.8631, abs=1e-4) and hi == pytest.approx(2.0232, abs=1e-4)


def test_moving_optimum_near_aligned_distal_links(result):
    q = np.array(result.summary["moving_best_q"])
    # The paper: q = [2.02, -2.34, 0.00], where links 2 and 3 align.
    assert q[0] == pytest.approx(2.02, abs=0.01)
    assert abs(q[2]) < 0.15
    assert q[1] == pytest.approx(-2.34, abs=0.06)


def test_more_than_twofold_improvement(result):
    s = result.summary
    assert s["moving_best_accel"] > 2.0 * s["static_best_accel"]
    # Fig. 3 caption: stationary prefers (a) to (c), moving prefers (d) to (b).
    assert s["static_best_accel"] > s["static_at_moving_best"]
    assert s["moving_best_accel"] > s["moving_at_static_best"]
    # Fig. 3b: velocity changes little at the best static posture.
    assert s["moving_at_static_best"] == pytest.approx(s["static_best_accel"], rel=0.1)


def test_sensitivity_to_resolution(result):
    rows = {r["points"]: r for r in result.summary["sensitivity"]}
    # A coarse grid misses the narrow peak by the junction; the fine one finds it.
    assert rows[24]["refined_ratio"] < 2.0
    assert rows[1599]["refined_ratio"] > 2.0
    assert rows[1599]["refined_ratio"] == pytest.approx(result.summary["ratio"])
    # The static optimum does not depend on the grid once refined.
    statics = [r["static_refined_accel"] for r in rows.values()]
    assert np.ptp(statics) < 0.01 * np.mean(statics)


def test_checks_all_agree(result):
    # Regression guard: every claim of the paper we check is reproduced.
    failed = [c.claim for c in result.checks if not c.passed]
    assert not failed
    names = " ".join(c.claim for c in result.checks)
    assert "twofold" in names and "vertex" in names


def test_optima_recompute_from_the_public_api(result):
    """Not the study's own flags: the reported optima, evaluated again from scratch."""
    from dynmanip.redundancy import self_motion_velocity

    robot, s = chiacchio3(), result.summary
    for key, accel, moving in (
        ("static_best_q", "static_best_accel", False),
        ("moving_best_q", "moving_best_accel", True),
    ):
        q = np.array(s[key])
        # the end-effector is where the study's start q = [pi/2, -pi/2, -pi/2] puts it
        np.testing.assert_allclose(robot.position(q), [0.8, 0.5], atol=1e-9)
        qd = self_motion_velocity(robot.jacobian(q), 0, 1.0) if moving else None
        a = analyze(robot, q, qd, direction=[-1.0, 0.0])
        assert a.directional.max == pytest.approx(s[accel], rel=1e-9), key


def test_extrema_at_vertex_changes(result):
    for cond in ("static", "moving"):
        ex = result.summary["extrema"][cond]
        assert ex["changes"], cond
        assert all(c["at_extremum"] for c in ex["changes"])
        maxima = [e for e in ex["extrema"] if e["kind"] == "max"]
        assert maxima and all(e["vertex_change"] for e in maxima)


def test_report_section(result):
    text = result.report
    assert text.startswith("## Case study B")
    for phrase in ("Sensitivity", "branch", "| quantity / claim"):
        assert phrase in text
    # The section links its figures from its own folder (OUT/case-b/report.md);
    # the combined OUT/report.md rewrites them (tests/test_report_index.py).
    assert "](figure3.png)" in text and "](figure4.png)" in text
    assert (result.out_dir / "report.md").read_text() == text


def test_figure4_csv_matches_summary(result):
    with (result.out_dir / "figure4.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert {"q1", "static_accel", "moving_accel", "moving_active", "grid"} <= set(rows[0])
    q1 = np.array([float(r["q1"]) for r in rows])
    assert np.all(np.diff(q1) > 0)
    mv = np.array([float(r["moving_accel"]) if r["moving_accel"] else np.nan for r in rows])
    st = np.array([float(r["static_accel"]) if r["static_accel"] else np.nan for r in rows])
    # The optima are at least as good as every plotted sample (refinement only improves).
    assert np.nanmax(st) <= result.summary["static_best_accel"] + 1e-9
    assert np.nanmax(mv) <= result.summary["moving_best_accel"] + 1e-9
    assert np.nanmax(mv) > 0.95 * result.summary["moving_best_accel"]


def test_figure3_csv_has_four_panels(result):
    with (result.out_dir / "figure3.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    panels = {r["panel"] for r in rows}
    assert panels == {"a", "b", "c", "d"}
    lines = {r["panel"] for r in rows if r["item"] == "leftward_line"}
    assert lines == panels
    # The leftward line of panel (d) is as long as the moving optimum.
    d_line = [r for r in rows if r["panel"] == "d" and r["item"] == "leftward_line"]
    assert -float(d_line[1]["x"]) == pytest.approx(result.summary["moving_best_accel"], rel=1e-6)
    assert float(d_line[1]["y"]) == pytest.approx(0.0, abs=1e-9)


# ---------------------------------------------------------------------------
# Plot functions: assert on the artists
# ---------------------------------------------------------------------------


def test_plot_posture_panel_draws_line_to_polytope_boundary():
    robot = chiacchio3()
    q = np.array([np.pi / 2, -np.pi / 2, -np.pi / 2])
    qd = np.array([1.0, -1.0, 2.0])
    a = analyze(robot, q, qd, direction=[-1, 0])
    fig, ax = plt.subplots()
    out = plot_posture_panel(a, robot.link_points(q)[:, :2], ax, scale=0.01, title="t")
    assert out is ax
    line = [ln for ln in ax.get_lines() if ln.get_label() == "largest leftward acceleration"]
    assert len(line) == 1
    xs, ys = line[0].get_data()
    assert xs[0] == pytest.approx(0.8) and ys[0] == pytest.approx(0.5)
    assert ys[1] == pytest.approx(0.5)  # horizontal
    assert (xs[0] - xs[1]) / 0.01 == pytest.approx(a.directional.max, rel=1e-9)
    labels = [p.get_label() for p in ax.patches]
    assert "acceleration polytope" in labels and "ellipsoid, gravity only (robot at rest)" in labels
    assert ax.get_title() == "t"
    plt.close(fig)


def test_plot_posture_panel_stationary_has_no_gravity_ellipsoid():
    robot, q = chiacchio3(), np.array([1.6, -1.6, -1.4])
    fig, ax = plt.subplots()
    plot_posture_panel(analyze(robot, q, direction=[-1, 0]), robot.link_points(q)[:, :2], ax)
    labels = [p.get_label() for p in ax.patches]
    assert labels == ["acceleration polytope", "ellipsoid, same correction as the polytope"]
    plt.close(fig)


def test_plot_capability_sweep_artists():
    q1 = np.linspace(1.0, 2.0, 11)
    st = np.linspace(40, 60, 11)
    mv = st.copy()
    mv[-1] = np.nan
    fig, ax = plt.subplots()
    out = plot_capability_sweep(q1, st, mv, ax, marks=[(1.5, 50.0, "(a)")], q1_range=(1.0, 2.0))
    assert out is ax
    labels = [ln.get_label() for ln in ax.get_lines()]
    assert "stationary" in labels and any(lab.startswith("moving") for lab in labels)
    assert [t.get_text() for t in ax.texts] == ["(a)"]
    assert ax.get_ylim()[0] == 0
    plt.close(fig)
