"""A corpus of bad input (issue 10): each case is one line on stderr and exit status 2 from
the command line, or the documented exception from the library.

Cases are grouped by what they exercise: the one number grammar, trajectory CSV files,
policy files, resource bounds, output that cannot be written, Dask schedulers that do
not answer, and what a failed run leaves behind.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import re
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import dynmanip as dm
from dynmanip import redundancy
from dynmanip.cli import main
from dynmanip.robot import chiacchio3

DATA = Path(__file__).parent / "data"
SRC = Path(__file__).resolve().parents[1] / "src"
POLICY = SRC / "dynmanip" / "data" / "case_c_policy.json"
CASE_A = ["--q", "pi/2,-pi/2,-pi/2"]
POSTURE = ["--q", "1.5708,-1.5708,-1.5708", "--direction", "-1,0"]
NOWHERE = os.path.join(os.devnull, "out")  # an --out that can never be made


def one_error_line(capsys, argv: list[str], needle: str) -> str:
    """Run the command line in-process; assert exit 2, no stdout and one line on stderr."""
    code = main(argv)
    captured = capsys.readouterr()
    assert code == 2, (code, captured.err)
    assert captured.out == ""
    assert captured.err.count("\n") == 1 and captured.err.endswith("\n"), captured.err
    assert "Traceback" not in captured.err
    assert needle in captured.err, captured.err
    return captured.err


def run_module(*argv: str, cwd: Path | None = None, env: dict | None = None, **kwargs):
    """``python -m dynmanip ARGV`` in a fresh interpreter with buffered stdout."""
    environ = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    environ["PYTHONPATH"] = os.pathsep.join(filter(None, [str(SRC), environ.get("PYTHONPATH")]))
    environ["MPLBACKEND"] = "Agg"
    environ.update(env or {})
    return subprocess.run(
        [sys.executable, "-m", "dynmanip", *argv],
        capture_output=kwargs.pop("capture_output", True),
        text=True,
        cwd=cwd,
        env=environ,
        timeout=kwargs.pop("timeout", 120),
        **kwargs,
    )


# --- One number grammar (item 16) ----------------------------------------------------

NUMBER_CASES = [
    # expressions of inf, or with two signs, used to be read as 0 and pi
    (["analyze", "--q", "pi/inf,0,0"], "'pi/inf' is not a number"),
    (["analyze", "--q", "+-pi,0,0"], "'+-pi' is not a number"),
    (["analyze", "--q", "+-1,0,0"], "'+-1' is not a number"),
    (["analyze", "--q", "pi/-2,0,0"], "'pi/-2' is not a number"),
    (["analyze", "--q", "pi*1e308,0,0"], "'pi*1e308' is not a finite number"),
    (["analyze", "--q", "1e400,0,0"], "'1e400' is not a finite number"),
    (["analyze", "--q", "1,inf,0"], "'inf' is not a finite number"),
    (["analyze", "--q", "\u0661,0,0"], "is not a number"),  # an Arabic-Indic digit one
    (["analyze", "--q", "0x1,0,0"], "'0x1' is not a number"),
    # scalar and whole-number options follow the same grammar
    (["analyze", *CASE_A, "--gravity", "9_81"], "'9_81' is not a number"),
    (["analyze", *CASE_A, "--payload", "pi/inf"], "'pi/inf' is not a number"),
    (["velocity", *CASE_A, "--speed", "1_0"], "'1_0' is not a number"),
    (["posture", *POSTURE, "--points", "1_0"], "'1_0' is not a whole number"),
    (["posture", *POSTURE, "--points", "2.5"], "'2.5' is not a whole number"),
    (["sweep", "--samples", "1_000", "--out", NOWHERE], "'1_000' is not a whole number"),
    (["sweep", "--samples", "10", "--seed", "9" * 5000, "--out", NOWHERE], "has too many digits"),
]


@pytest.mark.parametrize(("argv", "needle"), NUMBER_CASES)
def test_number_grammar_errors(capsys, argv, needle):
    one_error_line(capsys, argv, needle)


def test_the_grammar_accepts_what_the_readme_shows(capsys):
    assert main(["analyze", "--q", "-pi/2,+pi*0.5,PI", "--qd", ".5,1e0,-2.", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(data["q"], [-math.pi / 2, math.pi / 2, math.pi])
    np.testing.assert_allclose(data["qd"], [0.5, 1.0, -2.0])
    # whole numbers may be written in exponent form
    assert main(["posture", *POSTURE, "--points", "2e2", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["points"] == 400


# --- Trajectory CSV files (item 5) -----------------------------------------------------


def _csv(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "bad.csv"
    path.write_text(text)
    return path


CSV_CASES = [
    ("t,q1,q2,q3\n0,1,2,3\n1," + "1" * 200_000 + ",2,3\n", "line 3 (data row 2): a cell is longer"),
    ("t,q1," + "q" * 200_000 + ",q3\n0,1,2,3\n", "line 1 (the header): a cell is longer"),
    ("t,q1,q2,q3\n0,1,2,3\n" + "1," * 600_000 + "1\n", "line 3 is longer than 1,048,576"),
    ("t,q1,q2,q3\n0,1,2,3\n1,1\x002,2,3\n", "column q1: '1\\x002' is not a number"),
    (
        ",".join(["t", "q1", "q2", "q3", *(f"x{i}" for i in range(100_000))]) + "\n",
        "unexpected x0, x1, x2, x3, x4 and 99,995 more",
    ),
    ("t,q1,q2,q3," + ",".join(["q1"] * 10) + "\n", "repeated columns q1\n"),
    ("t,q1,q2,q3,\n0,1,2,3,4\n", "unexpected ''"),
    ("t,q1,q2,q3\n0,1,2,1_0\n", "column q3: '1_0' is not a number"),
]


@pytest.mark.parametrize(("text", "needle"), CSV_CASES, ids=range(len(CSV_CASES)))
def test_trajectory_csv_errors(tmp_path, capsys, text, needle):
    path = _csv(tmp_path, text)
    argv = ["trajectory", "--input", str(path), "--out", str(tmp_path / "out")]
    err = one_error_line(capsys, argv, needle.rstrip("\n"))
    assert len(err) < 400  # no cell and no column list is echoed whole
    assert not (tmp_path / "out").exists()


def test_header_check_is_linear_in_the_number_of_columns(tmp_path):
    """100 000 unknown columns are reported in well under a second (it took over a minute)."""
    import time

    from dynmanip.states import States, StatesFileError

    path = _csv(tmp_path, ",".join(["t", *(f"x{i}" for i in range(100_000))]) + "\n0\n")
    start = time.perf_counter()
    with pytest.raises(StatesFileError, match="and 99,995 more"):
        States.read_csv(path, 7)
    assert time.perf_counter() - start < 2.0


def test_binary_and_endless_inputs_are_refused_without_reading_them_whole(tmp_path, capsys):
    argv = ["trajectory", "--input", "/dev/zero", "--out", str(tmp_path / "out")]
    one_error_line(capsys, argv, "is longer than")


def test_csv_cells_use_the_same_grammar(tmp_path):
    from dynmanip.states import States, StatesFileError

    good = tmp_path / "pi.csv"
    good.write_text("t,q1\n0,pi/2\n1,-pi*0.5\n2,.5e1\n")
    np.testing.assert_allclose(States.read_csv(good, 1).q[:, 0], [math.pi / 2, -math.pi / 2, 5])
    for cell, kind in [
        ("1_0", "not a number"),
        ("+-pi", "not a number"),
        ("pi/inf", "not a number"),
    ]:
        bad = tmp_path / "bad.csv"
        bad.write_text(f"t,q1\n0,1\n1,{cell}\n")
        with pytest.raises(StatesFileError, match=f"column q1: '{re.escape(cell)}' is {kind}"):
            States.read_csv(bad, 1)


# --- Policy files (item 6) -------------------------------------------------------------


def _policy(tmp_path: Path, text: str | bytes) -> Path:
    path = tmp_path / "policy.json"
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    return path


def _nested_parameter() -> str:
    data = json.loads(POLICY.read_text())
    data["policy"]["kp1"] = json.loads("[" * 900 + "]" * 900)
    return json.dumps(data)


POLICY_CASES = [
    ("[" * 100_000 + "]" * 100_000, "nests arrays or objects too deeply"),
    ('{"a":' * 50_000 + "1" + "}" * 50_000, "nests arrays or objects too deeply"),
    (_nested_parameter(), "kp1 must be a list of numbers, got [[[[["),
    ('{"format": "' + "x" * 100_000 + '"}', "policy format must be"),
    (b"\xff\xfe{}", "is not UTF-8 text"),
    (" " * (1 << 20) + "{}", "is larger than 1,048,576 bytes"),
]


@pytest.mark.parametrize(("text", "needle"), POLICY_CASES, ids=range(len(POLICY_CASES)))
def test_policy_file_errors(tmp_path, capsys, text, needle):
    err = one_error_line(capsys, ["lift", "--check", str(_policy(tmp_path, text))], needle)
    assert len(err) < 400


def test_policy_from_an_endless_file_is_refused(capsys):
    one_error_line(capsys, ["lift", "--check", "/dev/zero"], "is larger than")


def test_a_byte_order_mark_is_accepted_in_policy_files_as_in_csv_files(tmp_path, capsys):
    policy = tmp_path / "bom.json"
    policy.write_bytes(b"\xef\xbb\xbf" + POLICY.read_bytes())
    assert main(["lift", "--check", str(policy)]) == 0
    assert "meets the success criterion" in capsys.readouterr().out
    csv_file = tmp_path / "bom.csv"
    csv_file.write_bytes(b"\xef\xbb\xbft,q1,q2,q3\n0,1,2,3\n1,1,2,3\n")
    from dynmanip.states import States

    assert len(States.read_csv(csv_file, 3)) == 2


# --- Resource bounds (item 4) ----------------------------------------------------------

SIZE_CASES = [
    (["posture", *POSTURE, "--points", "1000000000"], "--points must be at most 100,000"),
    (["posture", *POSTURE, "--points", "1e9"], "--points must be at most 100,000"),
    (["posture", *POSTURE, "--max-points", "1e9"], "--max-points must be at most 100,000"),
    (["sweep", "--samples", "10", "--bins", "1000000000"], "--bins must be at most 10,000"),
    (["sweep", "--samples", "1e30"], "--samples must be at most 10,000,000,000"),
    (["sweep", "--grid", "100000"], "--grid must give at most 1e+10 states"),
    (["sweep", "--samples", "10", "--worst", "1e9"], "--worst must be at most 100,000"),
    (["sweep", "--samples", "10", "--chunk-size", "1e9"], "--chunk-size must be at most"),
    (["sweep", "--samples", "10", "--workers", "100000"], "--workers must be at most 256"),
    (["lift", "--budget", "1e12"], "--budget must be at most 1,000,000"),
    (["lift", "--workers", "5000"], "--workers must be at most 256"),
    (["lift", "--seed", "-1"], "--seed must be a non-negative integer"),
]


@pytest.mark.parametrize(("argv", "needle"), SIZE_CASES)
def test_sizes_above_their_bound_are_refused_before_any_work(tmp_path, capsys, argv, needle):
    out = tmp_path / "out"
    has_out = argv[0] in ("sweep", "lift")
    one_error_line(capsys, [*argv, *(["--out", str(out)] if has_out else [])], needle)
    assert not out.exists()


def test_trajectory_instants_are_bounded(tmp_path, capsys):
    path = tmp_path / "traj.csv"
    path.write_text("t,q1,q2,q3\n0,1,2,3\n1,1,2,3\n")
    argv = ["trajectory", "--input", str(path), "--out", str(tmp_path / "out")]
    one_error_line(
        capsys, [*argv, "--instants", ",".join(["0.5"] * 101)], "--instants must be at most 100"
    )


def _zero(t, q, qd):
    return np.zeros(3)


def _api_cases():
    from dynmanip.lift import LiftTask, policy_search
    from dynmanip.redundancy import posture_search, refine_posture
    from dynmanip.robot import chiacchio3
    from dynmanip.simulation import simulate
    from dynmanip.sweep import sweep

    arm = chiacchio3()
    q = np.array([[1.5708, -1.5708, -1.5708], [1.6, -1.6, -1.4]])
    task = LiftTask(chiacchio3(payload=6.5))
    return {
        "simulate 1e12 s": (
            lambda: simulate(arm, _zero, [0, 0, 0], duration=1e12),
            "at most 1e+07",
        ),
        "simulate overflowing ratio": (
            lambda: simulate(arm, _zero, [0, 0, 0], duration=1e308, dt=1e-10),
            "at most 1e+07",
        ),
        "sweep samples": (lambda: sweep(arm, samples=10**30), "samples must be at most"),
        "sweep grid": (lambda: sweep(arm, grid=10**4), "grid must give at most"),
        "sweep bins": (lambda: sweep(arm, samples=10, bins=10**9), "bins must be at most"),
        "sweep worst": (lambda: sweep(arm, samples=10, worst=10**9), "worst must be at most"),
        "sweep chunk": (
            lambda: sweep(arm, samples=10, chunk_size=10**9),
            "chunk_size must be at most",
        ),
        "posture refine points": (
            lambda: posture_search(arm, q, [-1, 0], refine_points=10**9),
            "refine_points must be at most 1,000",
        ),
        "posture refine levels": (
            lambda: refine_posture(arm, q, 0, [-1, 0], condition="static", levels=10**6),
            "levels must be at most 50",
        ),
        "search budget": (lambda: policy_search(task, budget=10**12), "budget must be at most"),
        "search workers": (
            lambda: policy_search(task, budget=10, workers=10**5),
            "workers must be at most 256",
        ),
        "search popsize": (
            lambda: policy_search(task, budget=10, popsize=10**9),
            "popsize must be at most",
        ),
    }


@pytest.mark.parametrize("case", list(_api_cases()))
def test_library_sizes_above_their_bound_raise_value_error(case):
    call, match = _api_cases()[case]
    with pytest.raises(ValueError, match=re.escape(match)):
        call()


def test_the_bounds_live_in_one_place():
    import dynmanip._validation as v
    from dynmanip import simulation

    assert simulation.MAX_STEPS is v.MAX_STEPS
    for name in ("MAX_POINTS", "MAX_SWEEP_STATES", "MAX_BINS", "MAX_BUDGET", "MAX_WORKERS"):
        assert name in v.__all__ and isinstance(getattr(v, name), int)


# --- Output that cannot be written, warnings (item 6) ----------------------------------

FULL = ["robots"], ["--help"], ["analyze", *CASE_A, "--json"], ["lift", "--check", str(POLICY)]


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full")
@pytest.mark.parametrize("argv", FULL, ids=lambda a: a[0])
def test_a_full_stdout_is_one_line_and_status_2(argv):
    with open("/dev/full", "w") as full:
        proc = run_module(*argv, stdout=full, stderr=subprocess.PIPE, capture_output=False)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.splitlines() == [
        f"{' '.join(['dynmanip', *argv[:1]]) if argv[0] != '--help' else 'dynmanip'}: error: "
        "cannot write to standard output: No space left on device"
    ]


def test_a_closed_stdout_is_one_line_and_status_2():
    """``dynmanip robots >&-``: nothing can be printed, so say so (as ls and cat do)."""
    proc = run_module(
        "robots",
        capture_output=False,
        stderr=subprocess.PIPE,
        preexec_fn=lambda: os.close(1),
    )
    assert proc.returncode == 2
    assert proc.stderr.splitlines() == [
        "dynmanip robots: error: cannot write to standard output: it is closed"
    ]


def test_a_reader_that_stops_reading_is_not_an_error():
    """``dynmanip ... | head``: silent, the command's status, no 'Exception ignored'."""
    read, write = os.pipe()
    os.close(read)
    try:
        proc = run_module("analyze", *CASE_A, "--json", stdout=write, capture_output=False,
                          stderr=subprocess.PIPE)  # fmt: skip
    finally:
        os.close(write)
    assert proc.returncode == 0 and proc.stderr == ""


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full")
def test_library_warnings_add_no_line_to_an_error():
    """At qd = 1e150 numpy and scipy warn of overflows; the failure is still one line."""
    with open("/dev/full", "w") as full:
        proc = run_module("analyze", "--q", "0,0,0", "--qd", "1e150,0,0", stdout=full,
                          stderr=subprocess.PIPE, capture_output=False)  # fmt: skip
    assert proc.returncode == 2
    assert len(proc.stderr.splitlines()) == 1, proc.stderr


def test_warnings_are_dropped_on_failure_and_shown_on_success(monkeypatch, capsys):
    import warnings

    import dynmanip.analysis as analysis

    real = analysis.analyze

    def warns(*args, fail: bool, **kwargs):
        warnings.warn("overflow encountered in dot", RuntimeWarning, stacklevel=1)
        if fail:
            raise ValueError("qd is too large: ...")
        return real(*args, **kwargs)

    monkeypatch.setattr(analysis, "analyze", lambda *a, **k: warns(*a, fail=True, **k))
    one_error_line(capsys, ["analyze", *CASE_A], "--qd is too large")
    monkeypatch.setattr(analysis, "analyze", lambda *a, **k: warns(*a, fail=False, **k))
    with pytest.warns(RuntimeWarning, match="overflow"):
        assert main(["analyze", *CASE_A]) == 0


_LOGS_THEN = """
import logging, sys
import dynmanip.analysis as analysis
import dynmanip as dm
from dynmanip import redundancy
from dynmanip.cli import main
from dynmanip.robot import chiacchio3

real = analysis.analyze

def logs_then(*args, **kwargs):
    logging.getLogger("somelib").warning("building the font cache")
    if {fail}:
        raise ValueError("qd is too large: ...")
    return real(*args, **kwargs)

analysis.analyze = logs_then
sys.exit(main(["analyze", "--q", "0,0,0"]))
"""


@pytest.mark.parametrize("fail", [True, False])
def test_library_log_records_are_dropped_on_failure_and_shown_on_success(fail):
    env = {**os.environ, "PYTHONPATH": str(SRC), "MPLBACKEND": "Agg"}
    proc = subprocess.run(
        [sys.executable, "-c", _LOGS_THEN.format(fail=fail)],
        capture_output=True, text=True, env=env, timeout=60,
    )  # fmt: skip
    if fail:
        assert proc.returncode == 2
        assert proc.stderr.splitlines() == ["dynmanip analyze: error: --qd is too large: ..."]
    else:
        assert proc.returncode == 0 and proc.stderr.splitlines() == ["building the font cache"]


def test_an_overflowing_speed_is_a_value_error_not_an_overflow(tmp_path, capsys):
    out = tmp_path / "fig"
    one_error_line(
        capsys, ["velocity", *CASE_A, "--speed", "1e300", "--out", str(out)], "--speed is too large"
    )
    assert not out.exists()


# --- Dask schedulers that do not answer (item 3) ---------------------------------------


@pytest.fixture
def silent_listener():
    """A TCP port that accepts connections and never says a word."""
    server = socket.create_server(("127.0.0.1", 0))
    accepted: list[socket.socket] = []
    stop = threading.Event()

    def serve():
        server.settimeout(0.1)
        while not stop.is_set():
            try:
                accepted.append(server.accept()[0])
            except OSError:
                continue

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    stop.set()
    thread.join()
    for conn in accepted:
        conn.close()
    server.close()


def test_a_scheduler_that_never_answers_times_out(tmp_path, silent_listener):
    pytest.importorskip("distributed")
    out = tmp_path / "out"
    start = time.monotonic()
    proc = run_module(
        "sweep", "--samples", "10", "--scheduler", silent_listener, "--timeout", "1",
        "--out", str(out), cwd=tmp_path, timeout=60,
    )  # fmt: skip
    assert time.monotonic() - start < 30  # it used to hang forever
    assert proc.returncode == 2
    assert proc.stderr.splitlines() == [
        f"dynmanip sweep: error: no answer from the Dask scheduler {silent_listener} within "
        "1 s (--timeout)"
    ]
    assert not out.exists() and os.listdir(tmp_path) == []


TIMEOUT_CASES = [
    (["--timeout", "5"], "--timeout applies to --workers or --scheduler"),
    (["--scheduler", "tcp://127.0.0.1:9", "--timeout", "0"], "--timeout must be a finite positive"),
    (
        ["--scheduler", "tcp://127.0.0.1:9", "--timeout", "inf"],
        "--timeout must be a finite positive",
    ),
    (["--scheduler", "tcp://127.0.0.1:9", "--timeout", "1e9"], "--timeout must be at most 3600 s"),
    (["--scheduler", "nonsense"], "--scheduler: missing port number"),
]


@pytest.mark.parametrize(("argv", "needle"), TIMEOUT_CASES)
def test_timeout_option_errors(tmp_path, capsys, argv, needle):
    pytest.importorskip("distributed")
    out = tmp_path / "out"
    one_error_line(capsys, ["sweep", "--samples", "10", *argv, "--out", str(out)], needle)
    assert not out.exists()


def test_library_sweep_on_a_cluster_without_workers_raises_cluster_error():
    distributed = pytest.importorskip("distributed")
    from dynmanip.robot import chiacchio3
    from dynmanip.sweep import ClusterError, sweep

    with (
        distributed.LocalCluster(n_workers=0, processes=False, dashboard_address=":0") as cluster,
        distributed.Client(cluster) as client,
    ):
        start = time.monotonic()
        with pytest.raises(ClusterError, match="has no worker that answers within 0.5 s"):
            sweep(chiacchio3(), samples=10, client=client, timeout=0.5)
        assert time.monotonic() - start < 10
    with pytest.raises(ValueError, match="timeout must be a finite positive"):
        sweep(chiacchio3(), samples=10, timeout=-1)


# --- What a failed run leaves behind (item 17) -----------------------------------------


def _failing_save_figure(*args, **kwargs):
    raise OSError(28, "No space left on device", "radius_histogram.png")


@pytest.mark.parametrize(
    "argv",
    [
        ["sweep", "--samples", "20", "--no-progress"],
        ["trajectory", "--input", "TRAJ", "--no-progress"],
        ["velocity", *CASE_A],
    ],
    ids=lambda a: a[0],
)
def test_a_run_that_fails_while_writing_removes_the_folder_it_made(
    tmp_path, capsys, monkeypatch, argv
):
    import dynmanip.report

    if "TRAJ" in argv:
        path = tmp_path / "traj.csv"
        path.write_text("t,q1,q2,q3\n0,1,-1,-1\n0.5,1.1,-1,-1\n1,1.2,-1,-1\n")
        argv = [str(path) if a == "TRAJ" else a for a in argv]
    monkeypatch.setattr(dynmanip.report, "save_figure", _failing_save_figure)
    out = tmp_path / "new" / "out"
    one_error_line(capsys, [*argv, "--out", str(out)], "No space left on device")
    assert not (tmp_path / "new").exists()
    # a folder that was there before is left as it was
    (tmp_path / "kept").mkdir()
    (tmp_path / "kept" / "mine.txt").write_text("keep me")
    one_error_line(capsys, [*argv, "--out", str(tmp_path / "kept")], "No space left")
    assert (tmp_path / "kept" / "mine.txt").read_text() == "keep me"


def test_dot_dot_in_out_makes_no_stray_folder(tmp_path, capsys, monkeypatch):
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    assert main(["sweep", "--samples", "20", "--out", "a/../../x", "--no-progress"]) == 0
    assert os.listdir(work) == []  # no stray "a"
    assert (tmp_path / "x" / "summary.json").is_file()
    assert f"wrote {tmp_path / 'x'}/radius_histogram" in capsys.readouterr().out


OUT_CASES = [
    (["sweep", "--samples", "20"], "exists and is not a folder"),
    (["lift", "--budget", "5"], "exists and is not a folder"),
    (["reproduce", "case-a"], "exists and is not a folder"),
    (["trajectory", "--input", str(POLICY)], "exists and is not a folder"),
]


@pytest.mark.parametrize(("argv", "needle"), OUT_CASES, ids=[c[0][0] for c in OUT_CASES])
def test_an_unusable_out_is_refused_before_any_work(tmp_path, capsys, argv, needle):
    blocker = tmp_path / "file"
    blocker.write_text("")
    start = time.monotonic()
    one_error_line(capsys, [*argv, "--out", str(blocker)], f"--out: {blocker} {needle}")
    one_error_line(capsys, [*argv, "--out", str(blocker / "sub")], "is not a folder")
    assert time.monotonic() - start < 10  # the lift's search never started


def test_local_dask_workers_leave_no_scratch_space(tmp_path):
    pytest.importorskip("distributed")
    work, scratch = tmp_path / "work", tmp_path / "tmp"
    work.mkdir()
    scratch.mkdir()
    proc = run_module(
        "sweep", "--samples", "300", "--workers", "1", "--out", "out", "--no-progress",
        cwd=work, env={"TMPDIR": str(scratch)}, timeout=180,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert os.listdir(work) == ["out"]
    assert os.listdir(scratch) == []  # no dask-scratch-space, here or in the working folder


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda arm: dm.analyze_batch(arm, [[0.0, 0.1, 0.2]], chunk_size=10**12), "chunk_size"),
        (lambda arm: redundancy.self_motion(arm, [1.0, 2.0, 0.5], points=10**9), "points"),
        (
            lambda arm: redundancy.trace_self_motion(arm, [1.0, 2.0, 0.5], max_points=10**9),
            "max_points",
        ),
    ],
)
def test_library_sizes_are_bounded_too(call, message):
    # the CLI checks these through the library, so a script gets the same bound
    with pytest.raises(ValueError, match=f"{message} must be at most"):
        call(chiacchio3())


def test_a_listener_that_is_not_a_dask_scheduler_is_named(tmp_path, capsys):
    # Before: Dask read the banner as a frame length and the CLI said "out of memory".
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(1)
    port = server.getsockname()[1]

    def greet():
        with contextlib.suppress(OSError):
            conn, _ = server.accept()
            conn.sendall(b"SSH-2.0-OpenSSH_9.6\r\n" * 64)
            time.sleep(5)
            conn.close()

    threading.Thread(target=greet, daemon=True).start()
    try:
        code = main(
            [
                "sweep",
                "--samples",
                "20",
                "--scheduler",
                f"tcp://127.0.0.1:{port}",
                "--timeout",
                "3",
                "--out",
                str(tmp_path / "x"),
            ]
        )
        err = capsys.readouterr().err
        assert code == 2 and err.count("\n") == 1, err
        assert "out of memory" not in err
    finally:
        server.close()


@pytest.mark.parametrize(
    "argv",
    [
        ["sweep", "--samples", "1" + "0" * 400, "--out", "x"],
        ["lift", "--budget", "1" + "0" * 400, "--out", "x"],
        [
            "posture",
            "--q",
            "1.5708,-1.5708,-1.5708",
            "--direction",
            "-1,0",
            "--points",
            "1" + "0" * 400,
        ],
    ],
    ids=["samples", "budget", "points"],
)
def test_counts_beyond_a_float_name_their_option(argv, capsys):
    # Before: "int too large to convert to float", naming nothing.
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2 and "must be at most" in err and "about 1e400" in err, err


@pytest.mark.parametrize("budget", [2.7, "5", float("inf")])
def test_policy_search_refuses_counts_it_would_truncate(budget):
    from dynmanip.lift import LiftTask, policy_search

    with pytest.raises(ValueError, match="budget must be a positive integer"):
        policy_search(LiftTask(chiacchio3(payload=6.5)), budget=budget)


def test_a_corrupt_case_in_the_output_folder_is_named(tmp_path, capsys):
    # Before: an AttributeError traceback (exit 1), or a JSON error without a file name.
    case = tmp_path / "R" / "case-b"
    case.mkdir(parents=True)
    (case / "report.md").write_text("## B\n")
    (case / "summary.json").write_text("[1, 2]")
    code = main(["reproduce", "case-a", "--out", str(tmp_path / "R")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "case-b/summary.json" in err, err


@pytest.mark.parametrize(
    ("option", "value", "message"),
    [
        ("seed", math.inf, "seed must be an integer >= 0"),
        ("seed", float("nan"), "seed must be an integer >= 0"),
        ("chunks_per_block", math.inf, "chunks_per_block must be a positive integer"),
        ("chunks_per_block", 2.5, "chunks_per_block must be a positive integer"),
    ],
)
def test_sweep_counts_are_checked_not_truncated(option, value, message):
    # Before: int(inf) escaped as an OverflowError, and nan was not named.
    from dynmanip.sweep import sweep

    with pytest.raises(ValueError, match=message):
        sweep(chiacchio3(), samples=10, **{option: value})
