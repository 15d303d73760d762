"""States: the one type for robot states in order, its CSV format and the analysis along it."""

from __future__ import annotations

import numpy as np
import pytest

from dynmanip.analysis import analyze
from dynmanip.simulation import Trajectory
from dynmanip.states import States, StatesFileError, analyze_along


def _swing(T=40):
    t = np.linspace(0.0, 2.0, T)
    q = np.column_stack([np.sin(t), 0.5 * np.cos(2 * t), 0.2 * t])
    qd = np.column_stack([np.cos(t), -np.sin(2 * t), np.full(T, 0.2)])
    return t, q, qd


def test_csv_round_trip_keeps_every_digit(tmp_path):
    t, q, qd = _swing()
    states = States.from_arrays(q, qd, t)
    back = States.read_csv(states.write_csv(tmp_path / "s.csv"), 3)
    for name in ("t", "q", "qd"):
        np.testing.assert_array_equal(getattr(back, name), getattr(states, name))
    assert back.qd_source == "given"
    extra = states.write_csv(tmp_path / "x.csv", extra={"radius": np.arange(len(t))})
    assert extra.read_text().splitlines()[0].endswith(",qd3,radius")
    with pytest.raises(StatesFileError, match="unexpected radius"):  # not silently ignored
        States.read_csv(extra, 3)


def test_without_qd_the_velocities_are_differentiated(tmp_path):
    t, q, qd = _swing(400)
    path = tmp_path / "q_only.csv"
    path.write_text(
        "q2,t,q1,q3\n"
        + "".join(f"{b!r},{s!r},{a!r},{c!r}\n" for s, (a, b, c) in zip(t.tolist(), q.tolist()))
    )  # columns in any order
    back = States.read_csv(path, 3)
    assert back.qd_source == "differentiated"
    np.testing.assert_array_equal(back.q, q)
    np.testing.assert_allclose(back.qd[1:-1], qd[1:-1], atol=1e-4)  # central differences
    np.testing.assert_array_equal(back.qd, np.gradient(q, t, axis=0))


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "empty file; expected a header row t, q1..q2"),
        ("t,q1\n0,1\n", "q2"),
        ("t,q1,q2,q1\n0,1,2,3\n", "repeated columns q1"),
        ("t,q1,q2\n0,1,2\n1,1_0,2\n", "line 3 (data row 2), column q1: '1_0' is not a number"),
        ("t,q1,q2\n0,1,2\n1,inf,2\n", "'inf' is not a finite number"),
        ("t,q1,q2\n0,1,2\n1,2\n", "line 3 (data row 2) has 2 cells, the header has 3"),
        ("t,q1,q2\n", "no data rows"),
        ("t,q1,q2\n" + "0," + "9" * 500 + ",1\n1,2,3\n", "is not a finite number"),
    ],
)
def test_bad_files_name_file_line_and_column(tmp_path, text, message):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(StatesFileError, match="^bad.csv: ") as info:
        States.read_csv(path, 2)
    assert message in str(info.value)
    assert len(str(info.value)) < 300  # a huge cell is not echoed whole
    assert isinstance(info.value, ValueError)


def test_unreadable_files(tmp_path):
    with pytest.raises(StatesFileError, match="cannot read"):
        States.read_csv(tmp_path / "missing.csv", 2)
    binary = tmp_path / "b.csv"
    binary.write_bytes(b"\xff\xfe\x00\x81garbage")
    with pytest.raises(StatesFileError, match="not a text CSV file"):
        States.read_csv(binary, 2)


def test_from_arrays_checks_its_input():
    t, q, qd = _swing(5)
    with pytest.raises(ValueError, match="t must increase strictly"):
        States.from_arrays(q, qd, t[::-1])
    with pytest.raises(ValueError, match="qd must have shape"):
        States.from_arrays(q, qd[:, :2], t)
    with pytest.raises(ValueError, match="at least two states"):
        States.from_arrays(q[:1])
    np.testing.assert_array_equal(States.from_arrays(q, qd).t, np.arange(5.0))


def test_at_most_keeps_every_kth_state():
    t, q, qd = _swing(10)
    s = States.from_arrays(q, qd, t)
    assert len(s.at_most(10)) == 10 and len(s.at_most(4)) == 4  # stride 3: rows 0, 3, 6, 9
    np.testing.assert_array_equal(s.at_most(4).t, t[::3])
    assert type(s.at_most(3)) is States


def test_analyze_along_is_analyze_at_every_state(arm):
    t, q, qd = _swing(12)
    res = analyze_along(arm, States.from_arrays(q, qd, t), direction=[0.0, 1.0], chunk_size=5)
    assert len(res.radius) == 12
    for i in range(12):
        a = analyze(arm, q[i], qd[i], direction=[0.0, 1.0])
        assert res.margin[i] == pytest.approx(a.margin, rel=1e-12, abs=1e-12)
        assert res.directional[i] == pytest.approx(a.directional.max, rel=1e-12)


def test_a_trajectory_is_a_sequence_of_states():
    assert issubclass(Trajectory, States)
