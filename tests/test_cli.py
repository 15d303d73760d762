"""The analyze command: its JSON contract, vector parsing and one-line errors."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from dynmanip.cli import main

KEYS = {
    "robot", "q", "qd", "M", "C", "G", "J", "jdot_qdot", "x_vel", "x_grav", "x_bias",
    "polytope", "ellipsoid", "ellipsoid_gravity_only", "radius", "margin",
}  # fmt: skip
ADDED_KEYS = {"task_axes", "task_scale"}  # issue 11: the task components and r*'s weights
KEYS |= {"tau_min", "tau_max", "x_fric", "qd_within_limits", "over_speed_joints"}  # issue 11


def run_cli(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_analyze_json_has_exactly_the_contract_keys(capsys):
    code, out, err = run_cli(
        capsys, "analyze", "--robot", "chiacchio3", "--q", "1.5708,-1.5708,-1.5708",
        "--qd", "1,1,1", "--json",
    )  # fmt: skip
    assert code == 0 and err == ""
    data = json.loads(out)
    assert set(data) == KEYS | ADDED_KEYS
    assert set(data["polytope"]) == {
        "vertices", "normals", "offsets", "centroid", "vertices_enumerated",
    }  # fmt: skip
    assert data["task_axes"] == ["x", "y"] and data["task_scale"] is None
    assert set(data["ellipsoid"]) == {"center", "axes", "radii"}
    np.testing.assert_allclose(data["x_vel"], [1.072, 3.697], atol=5e-4)
    axes = np.array(data["ellipsoid"]["axes"])
    np.testing.assert_allclose(np.linalg.norm(axes, axis=1), 1.0)


def test_analyze_direction_and_negative_values(capsys):
    for style in (["--q", "-1.57,0.5,0"], ["--q=-1.57,0.5,0"], ["--q", "-pi/2,0.5,0"]):
        code, out, _ = run_cli(
            capsys, "analyze", *style, "--qd", "-1,0,2", "--direction", "-1,0", "--json"
        )
        assert code == 0
        data = json.loads(out)
        assert data["q"][0] == pytest.approx(-1.57, abs=1e-3)
        assert data["directional"]["direction"] == [-1.0, 0.0]
        assert isinstance(data["directional"]["max"], float)


def test_analyze_directional_max_is_null_when_line_misses(capsys):
    # Fast enough that the polytope leaves the end-effector behind: sideways lines miss it.
    code, out, _ = run_cli(
        capsys, "analyze", "--q", "pi/2,-pi/2,-pi/2", "--qd", "4,4,4", "--direction", "1,0",
        "--json",
    )  # fmt: skip
    data = json.loads(out)
    assert code == 0 and data["margin"] < 0 and data["radius"] == 0
    assert data["directional"]["max"] is None


def test_analyze_table(capsys):
    code, out, _ = run_cli(capsys, "analyze", "--q", "pi/2,-pi/2,-pi/2", "--qd", "1,1,1")
    assert code == 0
    assert "acceleration radius r*" in out and "J_dot qd" in out and "-0.0000" not in out


def test_analyze_urdf_in_3d(capsys, data_dir):
    code, out, _ = run_cli(
        capsys, "analyze", "--urdf", str(data_dir / "spatial4.urdf"), "--frame", "tool",
        "--q", "0.1,0.5,-0.8,0.3", "--qd", "0.5,-1,1,2", "--direction", "0,0,1", "--json",
    )  # fmt: skip
    assert code == 0
    data = json.loads(out)
    assert len(data["x_vel"]) == 3 and np.array(data["polytope"]["normals"]).shape == (12, 3)
    assert np.array(data["ellipsoid"]["axes"]).shape == (3, 3)


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--q", "1,2"], "--q must have 3 entries"),
        (["--q", "1,nan,2"], "finite"),
        (["--q", "1,a,2"], "not a number"),
        (["--q", "1,2,3", "--qd", "1,2"], "--qd must have 3 entries"),
        (["--q", "1,2,3", "--direction", "0,0"], "non-zero"),
        (["--q", "1,2,3", "--direction", "1,0,0"], "--direction must have 2"),
        (["--q", "1,2,3", "--tau-limits", "1,0,1"], "positive"),
        (["--q", "1,2,3", "--robot", "nosuch"], "unknown robot 'nosuch'"),
        (["--q", "1,2,3", "--gravity", "nan"], "--gravity"),
        (["--q", "1,2,3", "--payload", "-1"], "payload"),
        (["--q", "1,2,3", "--urdf", "missing.urdf", "--frame", "tip"], "not found"),
        (["--q", "pi/0,0,0"], "'pi/0' is not a number"),
        (["--q", "1,,2"], "empty entry"),
        (["--q", "1_0,0,0"], "not a number"),
        (["--q", ""], "expected comma-separated numbers"),
        (["--q", "1,2,3", "--axes", "x,w"], "unknown component 'w'"),
        (["--q", "1,2,3", "--axes", "x,x"], "must not repeat"),
        (["--q", "1,2,3", "--axes", "x,y,rz", "--task-scale", "1,1"], "--task-scale must have 3"),
        (["--q", "1,2,3", "--axes", "x,y", "--task-scale", "1,0"], "must be positive"),
        (["--q", "1,2,3", "--robot", ""], "--robot needs a name"),
        (["--q", "1,2,3", "--qd", "1e200,0,0"], "qd is too large"),
    ],
)
def test_bad_input_gives_one_line_and_status_2(capsys, args, needle):
    code, out, err = run_cli(capsys, "analyze", *args)
    assert code == 2 and out == ""
    assert needle in err
    assert err.count("\n") == 1


def test_bad_urdf_is_one_line_even_from_the_native_parser(tmp_path, capfd, data_dir):
    """urdfdom prints to file descriptor 2 itself; capfd sees that, capsys would not."""
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'></robot")
    code = main(["analyze", "--urdf", str(bad), "--frame", "a", "--q", "0"])
    err = capfd.readouterr().err
    assert code == 2 and "cannot parse URDF" in err and err.count("\n") == 1
    no_effort = tmp_path / "no_effort.urdf"
    no_effort.write_text(
        (data_dir / "spatial4.urdf").read_text().replace(' effort="80"', ""), encoding="utf-8"
    )
    code = main(["analyze", "--urdf", str(no_effort), "--frame", "tool", "--q", "0,0,0,0"])
    err = capfd.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "effort" in err


def test_unwritable_output_folder_is_a_clean_error(capsys, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    code, _, err = run_cli(capsys, "reproduce", "case-a", "--out", str(blocker / "sub"))
    assert code == 2 and err.startswith("dynmanip reproduce: error:") and err.count("\n") == 1


def test_unknown_frame(capsys, data_dir):
    code, _, err = run_cli(
        capsys, "analyze", "--urdf", str(data_dir / "spatial4.urdf"), "--frame", "nope",
        "--q", "0,0,0,0",
    )  # fmt: skip
    assert code == 2 and "unknown frame 'nope'" in err and "tool" in err


def test_console_script_entry_point():
    out = subprocess.run(
        [sys.executable, "-m", "dynmanip", "analyze", "--q", "0,0", "--json"],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == [
        "dynmanip analyze: error: --q must have 3 entries for chiacchio3, got 2"
    ]


@pytest.mark.parametrize(
    ("message", "translated"),
    [
        ("q must have 3 entries for chiacchio3, got 2", "--q must have 3 entries for chiacchio3"),
        ("state 4: qd is too large: ...", "state 4: --qd is too large: ..."),
        ("tau_limits must be positive, got [1.0]", "--tau-limits must be positive"),
        ("q0: bad", "--q: bad"),
        ("M must be positive definite", "M must be positive definite"),  # not an option
        ("the polytope overflows", "the polytope overflows"),  # no leading argument name
    ],
)
def test_library_messages_are_told_in_option_terms(message, translated):
    from dynmanip.cli import in_option_terms

    options = {"q": "--q", "qd": "--qd", "tau_limits": "--tau-limits", "q0": "--q"}
    assert in_option_terms(message, options).startswith(translated)


# --------------------------------------------------------------- help, typos and progress
@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["analyze", "--directon=-1,0", "--q", "1,2,3"], "did you mean --direction?"),
        (["analyze", "--qq", "1,2,3"], "unrecognized option --qq; did you mean --q?"),
        (["analyze", "--q", "1,2,3", "--zzzz", "1"], "see 'dynmanip analyze --help'"),
    ],
)
def test_a_mistyped_option_is_named_with_the_closest_one(capsys, argv, message):
    # Before: "unrecognized arguments: --directon=-1,0", and --qq reported as a missing --q.
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err
    assert err.startswith("dynmanip analyze: error: unrecognized option"), err


def test_every_command_help_ends_with_an_example(capsys):
    from dynmanip.cli import _SUBCOMMANDS

    for name in _SUBCOMMANDS:
        assert main([name, "--help"]) == 0
        out = capsys.readouterr().out
        assert "examples:\n  dynmanip " + name in out, name
    assert main(["analyze", "--help"]) == 0
    out = capsys.readouterr().out
    assert "rad/s" in out and "rad (m for prismatic" in out


@pytest.mark.parametrize(
    "argv",
    [
        ["reproduce", "case-a", "--out", "{tmp}/r"],
        ["trajectory", "--input", "{tmp}/long.csv", "--out", "{tmp}/t"],
        ["sweep", "--samples", "60000", "--seed", "1", "--out", "{tmp}/s"],
    ],
    ids=lambda a: a[0],
)
def test_long_commands_show_progress_on_a_terminal_and_not_with_quiet(
    capsys, monkeypatch, tmp_path, argv
):
    t = np.linspace(0.0, 30.0, 20_000)  # long enough to outlast the bar's half-second delay
    q = np.column_stack([np.sin(t), np.cos(t), 0.5 * np.sin(2 * t)])
    np.savetxt(
        tmp_path / "long.csv",
        np.column_stack([t, q]),
        delimiter=",",
        header="t,q1,q2,q3",
        comments="",
    )
    argv = [a.format(tmp=tmp_path) for a in argv]
    assert main(argv) == 0  # not a terminal (captured): no bar
    assert capsys.readouterr().err == ""
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert "100%" in err, err
    assert main([*argv, "--quiet"]) == 0
    assert capsys.readouterr().err == ""
