"""The velocity-map study (issue 6): outputs, checks, and the case-C hook."""

from __future__ import annotations

import json

import matplotlib

matplotlib.use("Agg")

import pytest  # noqa: E402

from dynmanip.studies import CASES  # noqa: E402
from dynmanip.studies import velocity as study  # noqa: E402


def test_registered_after_the_paper_cases():
    names = list(CASES)
    assert CASES["velocity-map"] == "velocity"
    assert names.index("velocity-map") > names.index("case-a")


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("velocity-map")
    return out, study.run(out)


def test_run_writes_figures_data_and_report(run):
    tmp_path, res = run
    assert res.name == "velocity-map"
    assert res.report.startswith("## Beyond the paper: the velocity-bias map")
    for stem in ("velocity_bias_set", "robust_radius_case_a", "robust_radius_case_c"):
        for ext in ("png", "svg", "csv"):
            assert (tmp_path / f"{stem}.{ext}").is_file(), (stem, ext)
    summary = json.loads((tmp_path / "summary.json").read_text())
    # regression values (the library's, checked independently in test_velocity_map.py)
    assert summary["beta"] == pytest.approx(1.3083848, abs=1e-6)
    assert summary["beta_along_111"] == pytest.approx(1.2832, abs=1e-4)
    assert summary["beta"] <= summary["beta_upper"] <= summary["beta"] * (1 + 1e-6)
    assert summary["safe_speed"] == pytest.approx(5.1368813, abs=1e-6)
    assert summary["sweep"]["violations"] == 0
    cc = summary["case_c"]
    assert cc["available"] and cc["states"] > 100 and cc["violations"] == 0
    assert cc["min_margin"] >= -1e-9
    assert any("case C's lift" in c.claim and c.passed for c in res.checks)
    assert "Along case C's lift" in res.report
    assert all(c.passed for c in res.checks), [c.claim for c in res.checks if not c.passed]
    assert "| quantity / claim |" in res.report
    # every table row has the five columns (no stray '|' inside a cell)
    rows = [ln for ln in res.report.splitlines() if ln.startswith("| ")]
    assert all(ln.count("|") == 6 for ln in rows), rows


def test_report_links_resolve_and_name_no_machine(run):
    from _links import assert_links_resolve, assert_no_machine_paths

    tmp_path, res = run
    assert (tmp_path / "report.md").read_text() == res.report
    assert assert_links_resolve(tmp_path / "report.md", tmp_path) == 3
    assert_no_machine_paths(tmp_path, tmp_path)
