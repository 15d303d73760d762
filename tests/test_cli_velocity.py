"""Tests of ``dynmanip velocity`` (issue 6)."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from dynmanip import Robot, chiacchio3  # noqa: E402
from dynmanip.cli import build_parser, main  # noqa: E402
from dynmanip.velocity_map import velocity_analysis  # noqa: E402

DATA = Path(__file__).parent / "data"
CASE_A = "pi/2,-pi/2,-pi/2"


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_velocity_is_registered():
    assert "velocity" in build_parser().format_help()


def test_json_keys_and_values_match_library(capsys):
    argv = ["velocity", "--robot", "chiacchio3", "--q", CASE_A, "--speed", "5.5"]
    out = _json(capsys, [*argv, "--fraction", "0.5", "--json"])
    for key in ("H", "beta", "robust_radius", "stationary_radius", "safe_speed", "zero_speed"):
        assert key in out
    H = np.array(out["H"])
    assert H.shape == (2, 3, 3)
    va = velocity_analysis(chiacchio3(), [np.pi / 2, -np.pi / 2, -np.pi / 2])
    np.testing.assert_allclose(H, va.H, atol=1e-12)
    # regression values (the library's, checked independently in test_velocity_map.py)
    assert out["beta"] == pytest.approx(1.3083848, abs=1e-6)
    assert out["robust_radius"] == pytest.approx(va.robustness.radius(5.5))
    assert 0 < out["robust_radius"] < out["stationary_radius"]
    assert out["safe_speed"] == pytest.approx(5.1368813, abs=1e-6)
    assert out["zero_speed"] == pytest.approx(5.7848323, abs=1e-6)
    assert out["speed"] == 5.5 and out["fraction"] == 0.5


def test_fraction_changes_safe_speed(capsys):
    lo = _json(capsys, ["velocity", "--q", CASE_A, "--fraction", "0.9", "--json"])
    hi = _json(capsys, ["velocity", "--q", CASE_A, "--fraction", "0.1", "--json"])
    assert lo["safe_speed"] < hi["safe_speed"] <= hi["zero_speed"] == lo["zero_speed"]


def test_urdf_arm_json(capsys):
    urdf = ["--urdf", str(DATA / "spatial3.urdf"), "--frame", "tip"]
    out = _json(capsys, ["velocity", *urdf, "--q", "0.3,-0.6,1.1", "--speed", "2", "--json"])
    assert np.array(out["H"]).shape == (3, 3, 3)
    robot = Robot.from_urdf(DATA / "spatial3.urdf", "tip")
    va = velocity_analysis(robot, [0.3, -0.6, 1.1])
    assert out["beta"] == pytest.approx(va.map.beta.beta)
    assert out["robust_radius"] == pytest.approx(va.robustness.radius(2.0))


def test_qd_limits_scale_speeds(capsys):
    plain = _json(capsys, ["velocity", "--q", CASE_A, "--json"])
    scaled = _json(capsys, ["velocity", "--q", CASE_A, "--qd-limits", "2,2,2", "--json"])
    # every joint limited to 2 rad/s: speeds in units of 2 rad/s, H four times larger
    np.testing.assert_allclose(np.array(scaled["H"]), 4 * np.array(plain["H"]), atol=1e-12)
    assert scaled["zero_speed"] == pytest.approx(plain["zero_speed"] / 2)
    assert scaled["qd_scale"] == [2.0, 2.0, 2.0]


def test_text_output(capsys):
    assert main(["velocity", "--q", CASE_A, "--speed", "3"]) == 0
    text = capsys.readouterr().out
    assert "tight beta (Eq. 19)" in text and "1.3084" in text
    assert "safe speed" in text and "5.1369" in text
    assert "zero speed" in text and "5.7848" in text
    assert "H_x" in text and "H_y" in text


def test_infinite_safe_speed_is_worded_not_printed_as_inf():
    from dynmanip.cli.velocity import _speed

    assert _speed(float("inf")).startswith("never")
    assert _speed(2.5).strip() == "2.5000"


def test_out_writes_figure_and_data(tmp_path, capsys):
    out_dir = tmp_path / "fig"
    assert main(["velocity", "--q", CASE_A, "--speed", "3", "--out", str(out_dir)]) == 0
    text = capsys.readouterr().out
    for name in ("velocity.png", "velocity.svg", "velocity_bias_set.csv", "velocity_radius.csv"):
        assert (out_dir / name).is_file(), name
        assert f"wrote {out_dir / name}" in text
    with (out_dir / "velocity_radius.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    rob = velocity_analysis(chiacchio3(), [np.pi / 2, -np.pi / 2, -np.pi / 2]).robustness
    for row in rows[::40]:
        assert float(row["robust_radius"]) == pytest.approx(rob.radius(float(row["speed"])))
    with (out_dir / "velocity_bias_set.csv").open() as fh:
        header = next(csv.reader(fh))
    assert header[:2] == ["boundary_x", "boundary_y"]


def test_out_urdf_figure(tmp_path, capsys):
    urdf = ["--urdf", str(DATA / "spatial3.urdf"), "--frame", "tip"]
    out = _json(
        capsys, ["velocity", *urdf, "--q", "0.3,-0.6,1.1", "--out", str(tmp_path), "--json"]
    )
    assert (tmp_path / "velocity.png").is_file()
    assert str(tmp_path / "velocity.png") in out["files"]


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--q", "1,2"], "--q must have 3 entries"),
        (["--q", "1,2,x"], "not a number"),
        (["--q", CASE_A, "--fraction", "0"], "--fraction must lie in (0, 1]"),
        (["--q", CASE_A, "--fraction", "1.5"], "--fraction must lie in (0, 1]"),
        (["--q", CASE_A, "--fraction", "nan"], "--fraction"),
        (["--q", CASE_A, "--speed", "-1"], "--speed must be"),
        (["--q", CASE_A, "--speed", "inf"], "--speed must be"),
        (["--q", CASE_A, "--qd-limits", "1,0,1"], "--qd-limits must be positive"),
        (["--q", CASE_A, "--qd-limits", "1,1"], "--qd-limits must have 3"),
        (["--q", CASE_A, "--robot", "nope"], "unknown robot"),
        (["--q", CASE_A, "--urdf", "missing.urdf", "--frame", "tip"], "URDF file not found"),
        (["--q", CASE_A, "--urdf", str(DATA / "spatial3.urdf"), "--frame", "nope"], "frame"),
        (["--q", CASE_A, "--urdf", str(DATA / "spatial3.urdf")], "--frame"),
        ([], "required"),
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, argv, needle):
    code = main(["velocity", *argv])
    assert code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.endswith("\n")
    assert needle in err
