"""Case study A: the paper's printed values within their rounding, and the reproduction."""

from __future__ import annotations

import json

import numpy as np
import pytest

from dynmanip import analyze, chiacchio3
from dynmanip.plotting import figure1
from dynmanip.studies import case_a
from dynmanip.studies.paper import CASE_A_PRINTED as PAPER
from dynmanip.studies.paper import CASE_A_Q, PRINTED_ROUNDING

Q = [np.pi / 2, -np.pi / 2, -np.pi / 2]  # written out: the study's constant is checked below
ROUND = PRINTED_ROUNDING + 1e-12


def test_the_studys_posture_is_the_papers():
    np.testing.assert_array_equal(CASE_A_Q, Q)


@pytest.fixture(scope="module")
def at_w1():
    return analyze(chiacchio3(), Q, [1.0, 1.0, 1.0])


@pytest.mark.parametrize("name", ["M", "C", "J"])
def test_printed_terms_within_rounding(at_w1, name):
    np.testing.assert_allclose(getattr(at_w1.terms, name), PAPER[name], atol=ROUND, rtol=0)


def test_printed_jqd_is_really_jdot_qdot(at_w1):
    t = at_w1.terms
    np.testing.assert_allclose(t.jdot_qdot, PAPER["Jqd_label"], atol=ROUND, rtol=0)
    assert np.abs(t.J @ t.qd - PAPER["Jqd_label"]).max() > 1.0  # the label is wrong


def test_printed_velocity_bias_within_rounding(at_w1):
    np.testing.assert_allclose(at_w1.x_vel, PAPER["x_vel"], atol=ROUND, rtol=0)


def test_printed_gravity_implies_g_9_82():
    """G1 = G2 = 1.28 g here; the printed 12.569/12.570 bracket g = 9.820, not 9.81."""
    G981 = chiacchio3().gravity_torque(Q)
    G982 = chiacchio3(gravity=9.82).gravity_torque(Q)
    assert G981[0] == pytest.approx(1.28 * 9.81) and G981[0] == pytest.approx(G981[1])
    assert np.abs(G981 - PAPER["G"]).max() > 0.01
    np.testing.assert_allclose(G982, PAPER["G"], atol=0.001, rtol=0)


def test_beta_and_figure2_claims():
    data = case_a.sweep(num=201)
    ratio = np.linalg.norm(data.x_vel[1:], axis=1) / data.speed[1:] ** 2
    assert ratio.max() == pytest.approx(1.28, abs=0.005)
    peak = data.speed[np.argmax(data.radius)]
    assert 2.75 <= peak <= 3.25
    assert data.margin[-1] < 0 and data.radius[-1] == 0.0
    assert data.radius[0] < data.radius.max()


def test_reproduce_case_a_writes_figures_data_and_report(tmp_path):
    from dynmanip.studies import reproduce

    (res,) = reproduce(["case-a"], tmp_path)
    d = tmp_path / "case-a"
    for stem in ("figure1", "figure2"):
        assert (d / f"{stem}.png").stat().st_size > 10_000
        assert (d / f"{stem}.svg").exists()
    assert (d / "figure2.csv").read_text().startswith("omega,speed,radius,margin")
    summary = json.loads((d / "summary.json").read_text())
    # Refined, not grid values: the peak of r* and the speed where the end-effector leaves.
    assert summary["sweep"]["speed_at_radius_peak"] == pytest.approx(3.128, abs=5e-4)
    assert summary["sweep"]["speed_polytope_leaves_end_effector"] == pytest.approx(5.824, abs=5e-4)
    assert summary["sweep"]["beta_empirical"] == pytest.approx(1.2832, abs=1e-4)
    report = (tmp_path / "report.md").read_text()
    assert "J_dot qd" in report and "9.82" in report
    failed = {c.claim for c in res.checks if not c.passed}
    # Exactly the two gravity rows disagree with the printed digits (the paper used g ~ 9.82).
    assert failed == {"G", "x_grav"}


def test_figure1_draws_polytope_ellipsoids_and_markers(at_w1):
    import matplotlib.pyplot as plt

    fig = figure1(at_w1, chiacchio3().link_points(Q)[:, :2])
    ax = fig.axes[0]
    labels = [p.get_label() for p in ax.patches]
    assert labels == [
        "polytope (gravity + velocity)",
        "ellipsoid, gravity only",
        "ellipsoid, gravity + velocity",
    ]
    poly = ax.patches[0].get_xy()[:-1]
    np.testing.assert_allclose(poly, at_w1.terms.x + 0.02 * at_w1.polytope.vertices)
    marker_labels = {ln.get_label() for ln in ax.lines}
    assert {"end-effector", "polytope centroid", "gravity-only ellipsoid centre"} <= marker_labels
    plt.close(fig)
