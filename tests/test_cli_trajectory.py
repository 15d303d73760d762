"""``dynmanip trajectory``: results against the single-state analysis, plots, and CSV errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from dynmanip.analysis import analyze
from dynmanip.cli import main
from dynmanip.robot import chiacchio3, load_robot


def _write(path, header, rows):
    lines = [",".join(header)] + [",".join(str(v) for v in r) for r in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


def _planar_rows(with_qd=True, N=41):
    t = np.linspace(0.0, 2.0, N)
    q = np.column_stack([np.pi / 2 + 0.5 * t, -np.pi / 2 + np.sin(t), -np.pi / 2 - 0.3 * t])
    qd = np.column_stack([np.full(N, 0.5), np.cos(t), np.full(N, -0.3)])
    cols = [t[:, None], q] + ([qd] if with_qd else [])
    return t, q, qd, np.hstack(cols).tolist()


def _run(tmp_path, csv_path, *extra):
    out = tmp_path / "out"
    code = main(["trajectory", "--input", str(csv_path), "--out", str(out), *extra])
    return code, out


def test_planar_with_velocities_matches_analyze(tmp_path, capsys):
    t, q, qd, rows = _planar_rows()
    path = _write(tmp_path / "traj.csv", ["t", "q1", "q2", "q3", "qd1", "qd2", "qd3"], rows)
    code, out = _run(tmp_path, path, "--instants", "0.5,1.5", "--direction", "-1,0")
    assert code == 0
    text = capsys.readouterr().out
    assert "joint velocities: read" in text
    res = np.genfromtxt(out / "results.csv", delimiter=",", names=True)
    arm = chiacchio3()
    for i in (0, 17, 40):
        a = analyze(arm, q[i], qd[i], direction=[-1, 0])
        assert res["t"][i] == pytest.approx(t[i])
        assert res["radius"][i] == pytest.approx(a.radius, abs=1e-9)
        assert res["margin"][i] == pytest.approx(a.margin, abs=1e-9)
        assert res["x_vel_x"][i] == pytest.approx(a.x_vel[0], abs=1e-9)
        assert res["x_grav_norm"][i] == pytest.approx(np.linalg.norm(a.x_grav), abs=1e-9)
        assert res["directional"][i] == pytest.approx(a.directional.max, abs=1e-9)
    names = {p.name for p in out.iterdir()}
    assert {"capability_vs_time.png", "capability_vs_time.svg", "capability_vs_time.csv"} <= names
    assert {"polytope_t0p500.png", "polytope_t1p500.png", "polytope_t1p500.csv"} <= names
    summary = json.loads((out / "summary.json").read_text())
    assert summary["qd"] == "read" and summary["steps"] == 41


def test_velocities_by_differentiation_are_announced(tmp_path, capsys):
    t, q, _, rows = _planar_rows(with_qd=False)
    path = _write(tmp_path / "traj.csv", ["t", "q1", "q2", "q3"], rows)
    code, out = _run(tmp_path, path)
    assert code == 0
    assert "differentiated from q" in capsys.readouterr().out
    res = np.genfromtxt(out / "results.csv", delimiter=",", names=True)
    np.testing.assert_allclose(res["qd2"], np.gradient(q[:, 1], t))
    assert json.loads((out / "summary.json").read_text())["qd"].startswith("differentiated")
    # the default instants: start, middle, end
    assert {"polytope_t0p000.png", "polytope_t1p000.png", "polytope_t2p000.png"} <= {
        p.name for p in out.iterdir()
    }


def test_panda_trajectory(tmp_path, capsys):
    panda = load_robot("panda")
    t = np.linspace(0, 1, 11)
    q = np.array([0, -0.5, 0, -2.0, 0, 1.5, 0.8]) + 0.2 * t[:, None]
    path = _write(
        tmp_path / "p.csv", ["t"] + [f"q{i}" for i in range(1, 8)], np.hstack([t[:, None], q])
    )
    code = main(
        ["trajectory", "--robot", "panda", "--input", str(path), "--out", str(tmp_path / "o")]
    )
    assert code == 0
    res = np.genfromtxt(tmp_path / "o" / "results.csv", delimiter=",", names=True)
    a = analyze(panda, q[5], np.full(7, 0.2))
    assert res["radius"][5] == pytest.approx(a.radius, abs=1e-9)
    assert "x_vel_z" in res.dtype.names


def test_time_plot_shows_the_three_curves(tmp_path, monkeypatch):
    """Assert on the drawn artists, not just that a file exists."""
    import matplotlib.pyplot as plt

    import dynmanip.report as report

    seen = {}

    def keep(fig, stem):
        ax = fig.axes[0]
        seen[stem.name] = ([ln.get_label() for ln in ax.get_lines()], ax.get_xlabel())
        plt.close(fig)
        return []

    monkeypatch.setattr(report, "save_figure", keep)
    _, _, _, rows = _planar_rows()
    path = _write(tmp_path / "traj.csv", ["t", "q1", "q2", "q3", "qd1", "qd2", "qd3"], rows)
    assert _run(tmp_path, path, "--instants", "1")[0] == 0
    labels, xlabel = seen["capability_vs_time"]
    assert labels[:3] == ["acceleration radius r*", "|x_grav|", "|x_vel|"]
    assert xlabel == "time (s)"
    assert "polytope_t1p000" in seen


BAD_CASES = [
    # (header, rows, message fragment)
    (
        ["t", "q1", "q2"],
        [[0, 1, 2]],
        "expected columns t, q1..q3[, qd1..qd3] for a 3-joint robot; missing q3",
    ),
    (["t", "q1", "q2", "q3", "x"], [[0, 1, 2, 3, 4]], "unexpected x"),
    (["t", "q1", "q2", "q3", "qd1"], [[0, 1, 2, 3, 4]], "missing qd2, qd3"),
    (["t", "q1", "q1", "q3"], [[0, 1, 2, 3]], "repeated columns q1"),
    (
        ["t", "q1", "q2", "q3"],
        [[0, 1, 2, 3], [1, 1, "abc", 3]],
        "line 3 (data row 2), column q2: 'abc' is not a number",
    ),
    (
        ["t", "q1", "q2", "q3"],
        [[0, 1, 2, 3], [1, 1, 2, "nan"]],
        "line 3 (data row 2), column q3: 'nan' is not a finite number",
    ),
    (
        ["t", "q1", "q2", "q3"],
        [[0, 1, 2, 3], [1, "", 2, 3]],
        "line 3 (data row 2), column q1: '' is not a number",
    ),
    (
        ["t", "q1", "q2", "q3"],
        [[0, 1, 2, 3], [1, 1, 2]],
        "line 3 (data row 2) has 3 cells, the header has 4",
    ),
    (
        ["t", "q1", "q2", "q3"],
        [[0, 1, 2, 3], [0, 1, 2, 3]],
        "column t must increase strictly; data row 2",
    ),
    (["t", "q1", "q2", "q3"], [[0, 1, 2, 3]], "at least two rows are needed"),
    (["t", "q1", "q2", "q3"], [], "no data rows"),
]


@pytest.mark.parametrize(("header", "rows", "message"), BAD_CASES)
def test_csv_errors_name_row_and_column(tmp_path, capsys, header, rows, message):
    path = _write(tmp_path / "bad.csv", header, rows)
    code, out = _run(tmp_path, path)
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("dynmanip trajectory: error: bad.csv")
    assert message in err[0]
    assert not out.exists()  # nothing written on a bad input


def test_missing_file_and_bad_instants(tmp_path, capsys):
    code, _ = _run(tmp_path, tmp_path / "nope.csv")
    assert code == 2 and "cannot read" in capsys.readouterr().err
    _, _, _, rows = _planar_rows()
    path = _write(tmp_path / "traj.csv", ["t", "q1", "q2", "q3", "qd1", "qd2", "qd3"], rows)
    code, _ = _run(tmp_path, path, "--instants", "5")
    assert (
        code == 2
        and "--instants must lie in the trajectory's time range" in capsys.readouterr().err
    )
