"""Time and peak memory of the batched analysis against the number of states N, and sweeps on Dask.

Three measurements on the Panda, each size in a fresh worker process (one core each,
``OMP/OPENBLAS/MKL_NUM_THREADS=1``):

* ``keep``   -- ``analyze_batch(robot, Q, QD, facets=False)`` on N seeded states:
  the inputs and the per-state results stay in memory, so the peak grows with N
  and its bytes per state are what the figure shows;
* ``stream`` -- ``dynmanip.sweep.sweep(robot, samples=N)``: states generated chunk
  by chunk from the seed and reduced at once (each state analysed moving and at
  rest), so the peak does not grow with N;
* ``dask``   -- the same sweep on a ``distributed.LocalCluster`` of ``--workers``
  processes (one thread each): states per second, each worker's busy time, and
  the bytes of every task's arguments and result (the robot is scattered once,
  not sent per task; no per-state array comes back).

Peak memory is the process's peak resident set (``ru_maxrss``) minus its
resident set after the robot is loaded and 64 states analysed (what N adds),
and, up to ``--traced-max-exp``, the peak of ``tracemalloc`` (numpy's and
Python's allocations) in a second, untimed run (tracing slows the per-state
Python several-fold).

Run (from the repository root; ``--max-exp 7`` and the Dask run take minutes)::

    PYTHONPATH=src python benchmarks/bench_scaling.py --max-exp 5 --dask 0

``--json FILE`` writes the numbers, ``--figure FILE`` draws time and memory
against N.  Not part of the test suite.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one core per process, set before numpy loads its BLAS

import argparse  # noqa: E402
import json  # noqa: E402
import multiprocessing as mp  # noqa: E402
import pickle  # noqa: E402
import platform  # noqa: E402
import resource  # noqa: E402
import time  # noqa: E402
import tracemalloc  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402

import numpy as np  # noqa: E402


def _rss_mb() -> float:
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def _measure(mode: str, count: int, seed: int, traced_up_to: int) -> dict:
    """One size in this (fresh) process: wall and CPU seconds, peak memory."""
    from dynmanip import analyze_batch, load_robot
    from dynmanip.analysis._kernel import compiled_policy
    from dynmanip.sweep import sweep

    compiled_policy("always")  # the steady state: the compiled kernel loads in the warm-up
    robot = load_robot("panda")
    rng = np.random.default_rng(seed)
    analyze_batch(robot, *_states(robot, 64, rng))  # warm: imports, caches, pinocchio Data
    sweep(robot, samples=64, seed=seed, chunk_size=64)
    base_rss = _rss_mb()

    def run():
        if mode == "keep":
            Q, QD = _states(robot, count, rng)
            return float(analyze_batch(robot, Q, QD, facets=False).radius.min())
        return sweep(robot, samples=count, seed=seed).global_radius

    t0, c0 = time.perf_counter(), time.process_time()
    summary = run()
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    peak_rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # KB on Linux
    traced_peak = float("nan")
    if count <= traced_up_to:  # tracemalloc slows the per-state Python: a second, untimed run
        tracemalloc.start()
        run()
        traced_peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    return {
        "mode": mode,
        "states": count,
        "wall_s": wall,
        "cpu_s": cpu,
        "us_per_state_cpu": 1e6 * cpu / count,
        "traced_peak_mb": traced_peak / 2**20,
        "base_rss_mb": base_rss,
        "peak_rss_mb": peak_rss,
        "rss_growth_mb": max(0.0, peak_rss - base_rss),
        "bytes_per_state_traced": traced_peak / count,
        "bytes_per_state_rss": max(0.0, peak_rss - base_rss) * 2**20 / count,
        "min_radius": summary,
    }


def _states(robot, count, rng):
    Q = rng.uniform(robot.q_min, robot.q_max, (count, robot.n))
    QD = rng.normal(size=Q.shape)
    return Q, QD / np.linalg.norm(QD, axis=1)[:, None]


def in_fresh_process(mode: str, count: int, seed: int, traced_up_to: int) -> dict:
    with ProcessPoolExecutor(1, mp_context=mp.get_context("spawn")) as pool:
        return pool.submit(_measure, mode, count, seed, traced_up_to).result()


def on_dask(count: int, workers: int, seed: int) -> dict:
    """The sweep of ``count`` states on a local cluster: rate, busy time per worker, task bytes."""
    import logging
    import tempfile

    from distributed import Client, LocalCluster

    from dynmanip import load_robot
    from dynmanip.sweep import sweep
    from dynmanip.sweep._run import run_block
    from dynmanip.sweep._spec import sweep_spec

    robot = load_robot("panda")
    with tempfile.TemporaryDirectory(prefix="dynmanip-bench-") as scratch:
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",
            local_directory=scratch,
            silence_logs=logging.CRITICAL,
        )
        client = Client(cluster)
        try:
            sweep(robot, samples=10_000, seed=seed, client=client)  # workers warm, robot built
            client.get_task_stream()  # clear the record
            t0 = time.perf_counter()
            with _task_stream(client) as stream:
                res = sweep(robot, samples=count, seed=seed, client=client)
            wall = time.perf_counter() - t0
        finally:
            client.close()
            cluster.close()
    busy: dict[str, float] = {}
    per_worker: dict[str, int] = {}
    for task in stream.data:
        if "run_block" not in task["key"]:
            continue
        per_worker[task["worker"]] = per_worker.get(task["worker"], 0) + 1
        for part in task["startstops"]:
            if part["action"] == "compute":
                busy[task["worker"]] = busy.get(task["worker"], 0.0) + part["stop"] - part["start"]
    tasks = sum(per_worker.values())
    spec = sweep_spec(robot, samples=count, seed=seed, chunk_size=4096, chunks_per_block=8)
    block = spec.chunk_size * spec.chunks_per_block
    edges = np.linspace(0.0, 1.0, 41)
    one = run_block(robot, spec, 0, edges, 10)
    return {
        "states": count,
        "workers": workers,
        "wall_s": wall,
        "states_per_second": count / wall,
        "tasks": tasks,
        "busy_s_per_worker": busy,
        "tasks_per_worker": per_worker,
        "states_per_busy_second_per_worker": {
            w: per_worker[w] * block / t for w, t in busy.items() if t
        },
        "task_arguments_bytes": len(pickle.dumps((spec, 0, edges, 10))),
        "task_result_bytes": len(pickle.dumps(one)),
        "robot_scattered_once_bytes": len(pickle.dumps(robot)),
        "raw_arrays_if_gathered_bytes_per_task": spec.chunk_size * spec.chunks_per_block * 8 * 30,
        "global_radius": res.global_radius,
    }


class _task_stream:
    def __init__(self, client):
        from distributed import get_task_stream

        self._ctx = get_task_stream(client=client)

    def __enter__(self):
        return self._ctx.__enter__()

    def __exit__(self, *exc):
        return self._ctx.__exit__(*exc)


def figure(rows: list[dict], path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_t, ax_m) = plt.subplots(1, 2, figsize=(10, 4))
    for mode, label in (("keep", "analyze_batch (results kept)"), ("stream", "sweep (streamed)")):
        part = [r for r in rows if r["mode"] == mode]
        if not part:
            continue
        N = [r["states"] for r in part]
        per = 2 if mode == "stream" else 1  # a sweep analyses each state moving and at rest
        ax_t.loglog(N, [r["us_per_state_cpu"] / per for r in part], "o-", label=label)
        ax_m.loglog(N, [max(r["rss_growth_mb"], 0.1) for r in part], "o-", label=label)
    ax_t.set_xlabel("states N")
    ax_t.set_ylabel("CPU µs per analysis")
    ax_t.set_title("time per state")
    ax_m.set_xlabel("states N")
    ax_m.set_ylabel("peak RSS growth (MB)")
    ax_m.set_title("peak memory")
    for ax in (ax_t, ax_m):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    fig.tight_layout()
    fig.savefig(path)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--min-exp", type=int, default=3)
    parser.add_argument("--max-exp", type=int, default=6, help="largest N = 10^max_exp (stream)")
    parser.add_argument("--keep-max-exp", type=int, default=6, help="largest N kept in memory")
    parser.add_argument("--traced-max-exp", type=int, default=5, help="tracemalloc up to 10^this")
    parser.add_argument("--dask", type=int, default=0, help="states of the Dask sweep (0: none)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", default=None)
    parser.add_argument("--figure", default=None)
    args = parser.parse_args(argv)
    info = {
        "cpu": platform.processor() or "?",
        "cores_visible": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "load_average_1min": os.getloadavg()[0],
    }
    rows = []
    for mode, top in (("keep", args.keep_max_exp), ("stream", args.max_exp)):
        for e in range(args.min_exp, top + 1):
            row = in_fresh_process(mode, 10**e, args.seed, 10**args.traced_max_exp)
            rows.append(row)
            print(
                f"{mode:<6} N=1e{e}: {row['wall_s']:8.1f} s wall, "
                f"{row['us_per_state_cpu']:6.2f} CPU us/state, traced peak "
                f"{row['traced_peak_mb']:8.1f} MB, RSS growth {row['rss_growth_mb']:8.1f} MB "
                f"({row['bytes_per_state_rss']:8.1f} B/state)",
                flush=True,
            )
    dask = on_dask(args.dask, args.workers, args.seed) if args.dask else None
    if dask is not None:
        print(json.dumps(dask, indent=2))
    info["load_average_1min_after"] = os.getloadavg()[0]
    print("machine:", json.dumps(info))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"machine": info, "sizes": rows, "dask": dask}, fh, indent=2)
    if args.figure:
        figure(rows, args.figure)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
