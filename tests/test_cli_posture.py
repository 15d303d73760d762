"""Tests of ``dynmanip posture``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from dynmanip.cli import main
from dynmanip.robot import Robot

DATA = Path(__file__).parent / "data"
URDF = DATA / "redundant4.urdf"
START = ["--q", "1.5708,-1.5708,-1.5708", "--direction", "-1,0"]
KEYS = ("static_best_q", "static_best_accel", "moving_best_q", "moving_best_accel")


def run_json(capsys, argv):
    assert main(["posture", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_paper_case_json(capsys):
    # The paper's Figure 4 follows the start's elbow branch.
    out = run_json(
        capsys,
        [
            "--robot",
            "chiacchio3",
            *START,
            "--drive-joint",
            "1",
            "--speed",
            "1",
            "--branch",
            "start",
        ],
    )
    for key in (*KEYS, "moving_at_static_best", "static_at_moving_best", "ratio"):
        assert key in out
    assert out["method"] == "closed-form" and out["drive_joint"] == 1
    assert out["branch"].startswith("q3 < 0")
    q = np.array(out["moving_best_q"])
    assert q[0] == pytest.approx(2.02, abs=0.01) and abs(q[2]) < 0.15
    assert out["moving_best_accel"] > 2 * out["static_best_accel"]
    assert out["ratio"] == pytest.approx(out["moving_best_accel"] / out["static_best_accel"])
    # The self-motion velocity reported at the optimum drives joint 1 at 1 rad/s.
    assert out["moving_best_qd"][0] == pytest.approx(1.0)


def test_paper_case_text(capsys):
    assert main(["posture", *START]) == 0
    text = capsys.readouterr().out
    assert "best static posture" in text and "best moving posture" in text
    assert "closed form" in text and "moving optimum / static optimum" in text


def test_speed_scales_the_velocity(capsys):
    out = run_json(capsys, [*START, "--speed", "0.5", "--points", "200"])
    assert out["speed"] == 0.5
    assert out["moving_best_qd"][0] == pytest.approx(0.5)
    # Stationary results do not depend on the speed.
    ref = run_json(capsys, [*START, "--points", "200"])
    assert out["static_best_accel"] == pytest.approx(ref["static_best_accel"])


def test_default_searches_the_whole_loop_like_the_continuation(capsys):
    """The same arm as a planar chain (closed form) and as a URDF (continuation) agrees."""
    planar = run_json(capsys, [*START, "--points", "400"])
    urdf = run_json(
        capsys,
        ["--urdf", str(DATA / "chiacchio3_xz.urdf"), "--frame", "tip", "--axes", "xz", *START],
    )
    assert planar["branch"].startswith("both")
    np.testing.assert_allclose(planar["static_best_q"], urdf["static_best_q"], atol=2e-3)
    assert planar["static_best_accel"] == pytest.approx(urdf["static_best_accel"], rel=1e-3)
    assert planar["moving_best_accel"] == pytest.approx(urdf["moving_best_accel"], rel=2e-2)


def test_branch_and_range_options(capsys):
    both = run_json(capsys, [*START, "--branch", "both", "--points", "300"])
    start = run_json(capsys, [*START, "--branch", "start", "--points", "300"])
    assert both["points"] == 600 and start["points"] == 300
    assert both["static_best_accel"] >= start["static_best_accel"] - 1e-9
    ranged = run_json(capsys, [*START, "--range", "1.2,1.8", "--points", "300"])
    assert 1.2 <= ranged["static_best_q"][0] <= 1.8
    assert 1.2 <= ranged["moving_best_q"][0] <= 1.8
    assert ranged["moving_best_accel"] < 2 * ranged["static_best_accel"]  # peak excluded


def test_urdf_continuation(capsys):
    out = run_json(
        capsys,
        ["--urdf", str(URDF), "--frame", "tip", "--q", "0.3,0.6,-1.0,0.7", "--direction", "0,0,1"],
    )
    assert out["method"] == "continuation" and out["closed"]
    assert out["max_position_error"] < 1e-9
    robot = Robot.from_urdf(URDF, "tip")
    x0 = robot.position([0.3, 0.6, -1.0, 0.7])
    for key in ("static_best_q", "moving_best_q"):
        np.testing.assert_allclose(robot.position(out[key]), x0, atol=1e-9)
    assert out["static_best_accel"] > 0


def _one_error_line(capsys, argv, match):
    assert main(["posture", *argv]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert match in lines[0]
    assert "Traceback" not in captured.err


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--q", "1.5708,-1.5708,-1.5708", "--direction", "0,0"], "non-zero"),
        (["--q", "1.5708,-1.5708,-1.5708", "--direction", "-1,0,0"], "--direction"),
        ([*START, "--drive-joint", "4"], "--drive-joint"),
        ([*START, "--drive-joint", "0"], "--drive-joint"),
        (["--q", "0,0,0", "--direction", "-1,0"], "singular"),
        (["--q", "1,2", "--direction", "-1,0"], "--q"),
        # At the junction the self-motion turns back in joint 1.
        (["--q", "2.0231963422387,-2.3354784818,0", "--direction", "-1,0"], "cannot drive"),
        ([*START, "--range", "3,4"], "--range"),
        ([*START, "--range", "2,1"], "--range"),
        ([*START, "--points", "0"], "--points"),
        ([*START, "--speed", "nan"], "--speed"),
        (["--robot", "nosuch", *START], "unknown robot"),
        (
            ["--urdf", str(URDF), "--frame", "tip", "--axes", "xy"]
            + ["--q", "0.3,0.6,-1.0,0.7", "--direction", "1,0"],
            "exactly one",
        ),
    ],
)
def test_bad_input_one_line_exit_2(capsys, argv, match):
    _one_error_line(capsys, argv, match)


def test_no_redundancy(capsys, tmp_path):
    # The same arm with the wrist welded: 3 joints for a 3-D task.
    text = URDF.read_text().replace(
        '<joint name="wrist" type="revolute">', '<joint name="wrist" type="fixed">'
    )
    assert text != URDF.read_text()
    path = tmp_path / "arm3.urdf"
    path.write_text(text)
    argv = ["--urdf", str(path), "--frame", "tip", "--q", "0.3,0.6,-1.0", "--direction", "1,0,0"]
    _one_error_line(capsys, argv, "no redundancy")


def test_missing_required_option(capsys):
    assert main(["posture", "--q", "1,2,3"]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
