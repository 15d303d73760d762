"""The actuator options (issue 11) on every command that uses the torque limits."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from dynmanip.cli import main

CASE_A = ["--q", "pi/2,-pi/2,-pi/2"]
MOTORS = ["--no-load-speed", "4", "--viscous", "0.1", "--coulomb", "0.2"]


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_analyze_reports_the_box_at_qd_friction_and_the_flag(capsys):
    d = _json(capsys, ["analyze", *CASE_A, "--qd", "1,1,1", *MOTORS, "--json"])
    assert d["tau_max"] == [75.0, 22.5, 3.0] and d["tau_min"] == [-100.0, -30.0, -4.0]
    assert d["x_fric"][0] < 0 and d["qd_within_limits"] and d["over_speed_joints"] == []
    plain = _json(capsys, ["analyze", *CASE_A, "--qd", "1,1,1", "--json"])
    assert plain["tau_max"] == [100.0, 30.0, 4.0] and plain["x_fric"] == [0.0, 0.0]
    assert d["radius"] < plain["radius"]
    np.testing.assert_allclose(
        d["x_bias"], np.add(plain["x_bias"], d["x_fric"]), rtol=1e-12, atol=1e-12
    )
    flagged = _json(capsys, ["analyze", *CASE_A, "--qd", "1,1,1", "--qd-limits", "2,0.5,2",
                             "--json"])  # fmt: skip
    assert not flagged["qd_within_limits"] and flagged["over_speed_joints"] == [1]
    assert flagged["radius"] == plain["radius"]  # flagged, still analysed


def test_analyze_text_shows_the_flag(capsys):
    assert main(["analyze", *CASE_A, "--qd", "1,1,1", "--qd-limits", "0.5"]) == 0
    out = capsys.readouterr().out
    assert "tau_max at qd" in out
    assert "FLAGGED: qd is beyond the speed limits of joint(s) 1, 2, 3 (from 1)" in out


def test_velocity_reports_safe_speed_with_and_without_motors(capsys):
    d = _json(capsys, ["velocity", *CASE_A, *MOTORS, "--json"])
    assert d["safe_speed_actuators"] < d["safe_speed"]
    assert d["zero_speed_actuators"] < d["zero_speed"]
    assert d["empty_speed"] == 8.0
    plain = _json(capsys, ["velocity", *CASE_A, "--json"])
    assert plain["safe_speed"] == d["safe_speed"]
    assert plain["safe_speed_actuators"] == plain["safe_speed"]
    assert main(["velocity", *CASE_A, *MOTORS]) == 0
    assert "with the actuators" in capsys.readouterr().out


def test_velocity_keeps_its_own_qd_limits(capsys):
    d = _json(capsys, ["velocity", *CASE_A, "--qd-limits", "2,2,2", "--json"])
    assert d["qd_scale"] == [2.0, 2.0, 2.0]


def test_trajectory_writes_friction_and_box_columns(tmp_path, capsys):
    path = tmp_path / "states.csv"
    rows = ["t,q1,q2,q3,qd1,qd2,qd3"] + [
        f"{t},{1.5708},{-1.5708},{-1.5708},{t},{t},{t}" for t in (0.0, 0.5, 1.0)
    ]
    path.write_text("\n".join(rows) + "\n")
    out = tmp_path / "out"
    assert main(["trajectory", "--input", str(path), "--out", str(out), *MOTORS]) == 0
    with open(out / "results.csv") as f:
        table = list(csv.DictReader(f))
    assert float(table[2]["tau_max1"]) == pytest.approx(100 * (1 - 1 / 4))
    assert float(table[0]["x_fric_x"]) == 0.0 and float(table[2]["x_fric_x"]) < 0
    assert table[2]["qd_within_limits"] == "1"


def test_sweep_with_motors_has_smaller_radii(tmp_path, capsys):
    def run(name, *extra):
        out = tmp_path / name
        args = ["sweep", "--samples", "200", "--speed", "3", "--out", str(out), "--quiet"]
        assert main([*args, "--r-max", "200", *extra]) == 0
        return json.loads((out / "summary.json").read_text())

    ideal, motors = run("ideal"), run("motors", "--no-load-speed", "4")
    assert motors["mean_radius"] < ideal["mean_radius"]  # moving: the boxes shrink
    assert motors["mean_radius_static"] == ideal["mean_radius_static"]  # at rest: full boxes


def test_posture_accepts_the_actuators(capsys):
    argv = ["posture", "--q", "1.5708,-1.5708,-1.5708", "--direction", "-1,0", "--json"]
    ideal = _json(capsys, argv)
    motors = _json(capsys, [*argv, "--no-load-speed", "40"])  # self-motion reaches 26 rad/s
    assert motors["static_best_accel"] == pytest.approx(ideal["static_best_accel"])  # at rest
    assert motors["moving_best_accel"] != ideal["moving_best_accel"]


def test_lift_check_simulates_with_the_motor_line(capsys):
    from pathlib import Path

    policy = Path(__file__).resolve().parents[1] / "src/dynmanip/data/case_c_policy.json"
    assert main(["lift", "--check", str(policy)]) == 0
    ideal = capsys.readouterr().out
    code = main(["lift", "--check", str(policy), "--no-load-speed", "4"])
    motors = capsys.readouterr().out
    assert code in (0, 1) and motors != ideal  # a different simulation, a different cost


BAD = [
    (["--no-load-speed", "-4"], "--no-load-speed must be positive"),
    (["--no-load-speed", "0"], "--no-load-speed must be positive"),
    (["--viscous", "nan"], "--viscous must contain only finite numbers"),
    (["--coulomb", "-0.1"], "--coulomb must be non-negative"),
    (["--coulomb", "inf"], "--coulomb must contain only finite numbers"),
    (["--viscous", "abc"], "--viscous"),
]
BAD_STATE = [  # analyze only: velocity's --qd-limits is its speed scale, lift takes no state
    (["--qd-limits", "1,2"], "--qd-limits must have 1 or 3 entries"),
    (["--qd-limits", "nan"], "--qd-limits must contain only numbers"),
    (["--qd", "9,0,0", "--no-load-speed", "4"], "joint 1 moves at qd = 9 rad/s"),
]
BASE = {
    "analyze": ["analyze", *CASE_A],
    "velocity": ["velocity", *CASE_A],
    "lift": ["lift", "--check", "policy.json"],
}


@pytest.mark.parametrize(
    ("command", "argv", "needle"),
    [(c, a, n) for c in BASE for a, n in BAD] + [("analyze", a, n) for a, n in BAD_STATE],
)
def test_bad_actuator_values_exit_2_with_one_line(capsys, command, argv, needle):
    code = main([*BASE[command], *argv])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and needle in err
