"""Workspace sweeps: statistics against brute force, determinism, and Dask == in-process."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from distributed import Client, LocalCluster

from dynmanip.analysis import analyze_batch
from dynmanip.cli import main
from dynmanip.robot import chiacchio3, load_robot
from dynmanip.sweep import SweepStats, sweep, sweep_spec


def _all_states(spec):
    parts = [spec.chunk(c) for c in range(spec.n_chunks)]
    return tuple(np.concatenate([p[k] for p in parts]) for k in range(3))


def _assert_stats_equal(a: SweepStats, b: SweepStats):
    for f in dataclasses.fields(SweepStats):
        np.testing.assert_array_equal(getattr(a, f.name), getattr(b, f.name), err_msg=f.name)


def test_grid_covers_the_joint_ranges():
    arm = chiacchio3()
    spec = sweep_spec(arm, grid=3, speed=0.5, direction=[1, 1, 1], chunk_size=4)
    ids, Q, QD = _all_states(spec)
    assert spec.count == 27 and ids.tolist() == list(range(27))
    # Cell centres of [-pi, pi] split in 3: the limits themselves are not sampled.
    assert sorted(set(Q[:, 0].round(12))) == pytest.approx([-2 * np.pi / 3, 0.0, 2 * np.pi / 3])
    assert len({tuple(r) for r in Q.round(12)}) == 27
    np.testing.assert_allclose(QD, 0.5 / np.sqrt(3))


def test_grid_on_ur5_gives_distinct_poses():
    """Regression: an end-inclusive grid put -2 pi and 2 pi on the same pose, so a UR5
    grid of 3 had only 2 distinct poses mod 2 pi (and every point on a singularity)."""
    spec = sweep_spec(load_robot("ur5"), grid=3, speed=1.0)
    _, Q, _ = _all_states(spec)
    wrapped = np.mod(Q + np.pi, 2 * np.pi).round(9)
    assert len({tuple(r) for r in wrapped}) == 3**6


def test_samples_lie_within_limits_and_depend_only_on_seed_and_chunk():
    panda = load_robot("panda")
    a = sweep_spec(panda, samples=1000, seed=4, speed=1.5, chunk_size=300)
    b = sweep_spec(panda, samples=1000, seed=4, speed=1.5, chunk_size=300)
    _, Qa, QDa = a.chunk(2)
    _, Qb, QDb = b.chunk(2)
    np.testing.assert_array_equal(Qa, Qb)
    np.testing.assert_array_equal(QDa, QDb)
    _, Q, QD = _all_states(a)
    assert np.all(Q >= panda.q_min) and np.all(Q <= panda.q_max)
    np.testing.assert_allclose(np.linalg.norm(QD, axis=1), 1.5)
    other = sweep_spec(panda, samples=1000, seed=5, speed=1.5, chunk_size=300)
    assert not np.array_equal(other.chunk(2)[1], Qa)


def test_statistics_equal_brute_force_over_all_states():
    arm = chiacchio3()
    res = sweep(arm, samples=700, seed=9, speed=4.0, bins=12, worst=5, chunk_size=64)
    ids, Q, QD = _all_states(res.spec)
    moving = analyze_batch(arm, Q, QD).radius
    static = analyze_batch(arm, Q).radius
    st = res.stats
    assert st.count == 700
    assert res.global_radius == moving.min() and res.global_radius_static == static.min()
    assert res.mean_radius == pytest.approx(moving.mean(), rel=1e-12)
    np.testing.assert_array_equal(st.hist_moving, np.histogram(moving, st.edges)[0])
    np.testing.assert_array_equal(st.hist_static, np.histogram(static, st.edges)[0])
    assert st.hist_moving.sum() + st.above_moving == 700
    assert st.zero_moving == np.sum(moving == 0) > 0  # 4 rad/s pushes the origin outside
    order = np.lexsort((ids, moving))[:5]
    np.testing.assert_array_equal(st.worst_index, ids[order])
    np.testing.assert_array_equal(st.worst_q, Q[order])
    np.testing.assert_array_equal(st.worst_static, static[order])


def test_velocity_changes_the_distribution():
    """Guards that the moving case really uses qd (and the static case does not)."""
    arm = chiacchio3()
    slow = sweep(arm, samples=400, seed=1, speed=0.0, r_max=80.0)
    fast = sweep(arm, samples=400, seed=1, speed=5.0, r_max=80.0)
    np.testing.assert_array_equal(slow.stats.hist_static, fast.stats.hist_static)
    np.testing.assert_array_equal(slow.stats.hist_moving, slow.stats.hist_static)
    assert fast.global_radius < slow.global_radius


@pytest.fixture(scope="module")
def client():
    with (
        LocalCluster(
            n_workers=1, threads_per_worker=2, processes=False, dashboard_address=":0"
        ) as cluster,
        Client(cluster) as c,
    ):
        yield c


@pytest.mark.parametrize("robot_name", ["chiacchio3", "panda"])
def test_dask_sweep_equals_in_process(client, robot_name):
    robot = load_robot(robot_name)
    kw = dict(samples=3000, seed=2, speed=2.0, worst=7, chunk_size=250, chunks_per_block=2)
    local = sweep(robot, **kw)
    remote = sweep(robot, client=client, **kw)
    assert remote.scheduler != "in-process"
    _assert_stats_equal(local.stats, remote.stats)
    assert local.to_dict() | {"scheduler": None} == remote.to_dict() | {"scheduler": None}


class _RecordingClient:
    """A distributed.Client that records what sweep() scatters and submits."""

    def __init__(self, client):
        self._client = client
        self.scattered, self.submitted = [], []

    def __getattr__(self, name):
        return getattr(self._client, name)

    def scatter(self, data, **kwargs):
        self.scattered.append(data)
        return self._client.scatter(data, **kwargs)

    def submit(self, func, *args, **kwargs):
        self.submitted.append(args)
        return self._client.submit(func, *args, **kwargs)


def test_dask_sends_the_robot_once_and_no_raw_arrays(client):
    """Tasks get a block number and a scattered robot; results are small statistics."""
    from distributed import Future

    from dynmanip.robot import Robot

    robot = chiacchio3()
    rec = _RecordingClient(client)
    res = sweep(robot, samples=2000, seed=0, chunk_size=100, chunks_per_block=5, client=rec)
    assert res.spec.n_blocks == 4
    # The robot is scattered once; every task gets the same future, a block number and no
    # state arrays (states are generated on the workers from the seed).
    assert len(rec.scattered) == 1 and isinstance(rec.scattered[0], Robot)
    assert len(rec.submitted) == res.spec.n_blocks
    for args in rec.submitted:
        assert isinstance(args[0], Future)
        assert args[0].key == rec.submitted[0][0].key
        assert not any(isinstance(a, Robot) for a in args)
        assert all(not isinstance(a, np.ndarray) or a.size <= 1000 for a in args)
    assert sorted(args[2] for args in rec.submitted) == list(range(res.spec.n_blocks))
    # nothing of size N came back: the worst list is bounded by `worst`
    assert res.stats.worst_q.shape == (10, 3)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({}, "exactly one of grid"),
        ({"grid": 3, "samples": 4}, "exactly one of grid"),
        ({"grid": 0}, "grid must be a positive integer"),
        ({"samples": -5}, "samples must be a positive integer"),
        ({"samples": 5, "speed": -1.0}, "speed must be"),
        ({"samples": 5, "direction": [0, 0, 0]}, "direction must be a non-zero"),
        ({"samples": 5, "direction": [1, 0]}, "direction must have 3 entries"),
        ({"samples": 5, "bins": 0}, "bins must be"),
        ({"grid": 10**5}, "use samples="),
    ],
)
def test_bad_options(kwargs, message):
    with pytest.raises(ValueError, match=message):
        sweep(chiacchio3(), **kwargs)


def test_cli_sweep_writes_histogram_worst_and_summary(tmp_path, capsys):
    out = tmp_path / "sw"
    code = main(
        ["sweep", "--grid", "4", "--speed", "2", "--direction", "1,1,1", "--worst", "3"]
        + ["--out", str(out), "--no-progress"]
    )
    assert code == 0
    text = capsys.readouterr().out
    assert "states: 64 (grid 4^3" in text and "global acceleration radius" in text
    summary = json.loads((out / "summary.json").read_text())
    assert summary["states"] == 64 and summary["direction_mode"] == "given"
    hist = np.genfromtxt(out / "radius_histogram.csv", delimiter=",", names=True)
    assert hist["count_moving"].sum() + summary["above_histogram"] == 64
    worst = np.genfromtxt(out / "worst_states.csv", delimiter=",", names=True)
    assert worst.shape == (3,) and worst["radius_moving"][0] == pytest.approx(
        summary["global_radius"]
    )
    assert (out / "radius_histogram.png").stat().st_size > 0


def test_cli_sweep_on_local_workers(tmp_path, capsys):
    code = main(
        ["sweep", "--samples", "300", "--seed", "3", "--workers", "1", "--chunk-size", "100"]
        + ["--out", str(tmp_path), "--no-progress"]
    )
    assert code == 0
    assert "scheduler: tcp://" in capsys.readouterr().out
    local = sweep(chiacchio3(), samples=300, seed=3, chunk_size=100)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["global_radius"] == local.global_radius


def test_cli_sweep_direction_size_error(tmp_path, capsys):
    code = main(["sweep", "--samples", "5", "--direction", "1,0", "--out", str(tmp_path)])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--direction must have 3 entries" in err[0]


def test_one_robot_serves_many_threads():
    """The sweep's threads share one Robot: each thread has its own pinocchio Data, so
    concurrent evaluations give the serial answers (and no per-thread copy of the robot
    is kept alive after the robot itself is gone)."""
    import gc
    import weakref
    from concurrent.futures import ThreadPoolExecutor

    robot = chiacchio3()
    rng = np.random.default_rng(5)
    chunks = [(rng.uniform(-3, 3, (200, 3)), rng.normal(size=(200, 3))) for _ in range(8)]
    serial = [robot.batch_terms(Q, QD) for Q, QD in chunks]
    with ThreadPoolExecutor(max_workers=4) as pool:
        parallel = list(pool.map(robot.batch_terms, *zip(*chunks)))
    for a, b in zip(serial, parallel):
        for name in ("M", "C", "G", "J", "jdot_qdot", "x"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    ref = weakref.ref(robot)
    del robot, serial, parallel
    gc.collect()
    assert ref() is None
