"""The velocity-map study (issue 6): outputs, checks, and the case-C hook."""

from __future__ import annotations

import importlib.machinery
import json
import sys
import types

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from dynmanip import chiacchio3  # noqa: E402
from dynmanip.studies import CASES  # noqa: E402
from dynmanip.studies import velocity as study  # noqa: E402

FAKE = "dynmanip_test_fake_case_c"


def _swing(T: int = 50):
    """A smooth synthetic swing of the payload arm (stands in for case C's trajectory)."""
    t = np.linspace(0.0, 2.0, T)
    q0 = np.array([-np.pi / 2, 0.0, 0.0])
    amp = np.array([1.5, -1.0, 0.8])
    w = np.array([1.7, 2.3, 3.1])
    return t, q0 + amp * np.sin(np.outer(t, w)), amp * w * np.cos(np.outer(t, w))


@pytest.fixture
def fake_case_c(monkeypatch):
    module = types.ModuleType(FAKE)
    module.__spec__ = importlib.machinery.ModuleSpec(FAKE, loader=None)
    t, Q, QD = _swing()
    module.simulate_shipped_policy = lambda: types.SimpleNamespace(t=t, q=Q, qd=QD)
    module.case_c_robot = lambda: chiacchio3(payload=6.5)
    monkeypatch.setitem(sys.modules, FAKE, module)
    monkeypatch.setattr(study, "CASE_C_MODULE", FAKE)
    return module


def test_registered_after_the_paper_cases():
    names = list(CASES)
    assert CASES["velocity-map"] == "velocity"
    assert names.index("velocity-map") > names.index("case-a")


def test_run_writes_figures_data_and_report(tmp_path, monkeypatch):
    monkeypatch.setattr(study, "CASE_C_MODULE", "dynmanip_test_no_such_module")
    res = study.run(tmp_path)
    assert res.name == "velocity-map"
    assert res.report.startswith("## Beyond the paper: the velocity-bias map")
    for stem in ("velocity_bias_set", "robust_radius_case_a"):
        for ext in ("png", "svg", "csv"):
            assert (tmp_path / f"{stem}.{ext}").is_file(), (stem, ext)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["beta"] == pytest.approx(1.3083848, abs=1e-6)
    assert summary["beta_along_111"] == pytest.approx(1.2832, abs=1e-4)
    assert summary["beta"] <= summary["beta_upper"] <= summary["beta"] * (1 + 1e-6)
    assert summary["safe_speed"] == pytest.approx(5.1368813, abs=1e-6)
    assert summary["sweep"]["violations"] == 0
    assert summary["case_c"] == {
        "available": False,
        "reason": "module dynmanip_test_no_such_module is not available in this build",
    }
    assert all(c.passed for c in res.checks), [c.claim for c in res.checks if not c.passed]
    assert "not included in this build" in res.report
    assert "| quantity / claim |" in res.report
    # every table row has the five columns (no stray '|' inside a cell)
    rows = [ln for ln in res.report.splitlines() if ln.startswith("| ")]
    assert all(ln.count("|") == 6 for ln in rows), rows


def test_case_c_hook_includes_the_trajectory(tmp_path, fake_case_c):
    states, reason = study.case_c_states()
    assert reason == "" and states.q.shape == (50, 3)
    assert states.robot.payload == 6.5
    res = study.run(tmp_path)
    for ext in ("png", "svg", "csv"):
        assert (tmp_path / f"robust_radius_case_c.{ext}").is_file()
    cc = res.summary["case_c"]
    assert cc["available"] and cc["states"] == 50 and cc["violations"] == 0
    assert cc["min_margin"] >= -1e-9
    assert any("case C's lift" in c.claim and c.passed for c in res.checks)
    assert "Along case C's lift" in res.report


def test_case_c_hook_robot_attribute_and_fallback(fake_case_c):
    t, Q, QD = _swing(5)
    robot = chiacchio3(payload=1.0)
    fake_case_c.simulate_shipped_policy = lambda: types.SimpleNamespace(q=Q, qd=QD, robot=robot)
    states, _ = study.case_c_states()
    assert states.robot is robot
    np.testing.assert_array_equal(states.t, np.arange(5.0))  # no .t: the state index
    del fake_case_c.case_c_robot
    fake_case_c.simulate_shipped_policy = lambda: types.SimpleNamespace(q=Q, qd=QD)
    states, _ = study.case_c_states()
    assert states.robot.payload == 6.5 and "assumed" in states.source


def test_case_c_hook_reports_missing_pieces(fake_case_c):
    def missing():
        raise FileNotFoundError("src/dynmanip/data/case_c_policy.json")

    fake_case_c.simulate_shipped_policy = missing
    states, reason = study.case_c_states()
    assert states is None and "case_c_policy.json" in reason
    del fake_case_c.simulate_shipped_policy
    states, reason = study.case_c_states()
    assert states is None and "simulate_shipped_policy" in reason


def test_case_c_hook_does_not_hide_real_errors(fake_case_c):
    def broken():
        raise RuntimeError("integrator diverged")

    fake_case_c.simulate_shipped_policy = broken
    with pytest.raises(RuntimeError, match="diverged"):
        study.case_c_states()
