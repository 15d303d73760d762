"""Time of the work behind one slider move of ``dynmanip explore``, on the Panda.

One move = :meth:`dynmanip.explore.Explorer.frame` at the new state: the full
``dynmanip.analyze`` (dynamics terms, biases, polytope with vertices and facet
polygons, ellipsoids, r*, margin, directional capability) plus everything the
page draws of it (triangle meshes of the polytope, both ellipsoids and the
ball, the polytope's edges, the arrows, the readouts' HTML and the poses of
the URDF's visual meshes).  The states are a seeded random walk inside the
joint limits, as a drag produces them.  Target: under 5 ms per move (issue 13),
judged on the median; the 95th and 99th percentiles are printed beside it.

With ``--server`` (needs the ``[explore]`` extra) it also times the server's
side of a move, with no page connected: copying the Frame into a real viser
scene and the readouts (``ExplorerApp._draw``: the messages of the changed
properties queued), and encoding that batch for the wire as viser's sender
does (msgpack of the messages, zstd, the arrays appended raw), with the
bytes a move sends.  The page-side latency (the move reaching the browser
and drawn) is measured by ``tests/test_explore_browser.py``.

Run (from the repository root)::

    PYTHONPATH=src python benchmarks/bench_explore.py [--moves 2000] [--robot panda] [--server]

Not part of the test suite.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one core, set before numpy loads its BLAS

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

TARGET_MS = 5.0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="panda")
    parser.add_argument("--moves", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--server", action="store_true", help="also time the viser side")
    args = parser.parse_args()

    import dynmanip as dm
    from dynmanip.explore import Explorer, direction_from_angles, read_visuals

    robot = dm.load_robot(args.robot)
    visuals = []
    if robot.urdf_path:
        visuals = read_visuals(robot.urdf_path, {f.name for f in robot.pinocchio_model.frames})
    ex = Explorer(
        robot,
        visual_links=[v.link for v in visuals],
        visual_origins=[v.origin for v in visuals] or None,
    )
    rng = np.random.default_rng(args.seed)
    r = ex.q_ranges()
    q = np.asarray(ex.presets[0].q, dtype=float)
    qd = np.zeros(robot.n)
    d = direction_from_angles(robot.m, 30.0, 10.0)
    scale = ex.default_scale(q)
    for _ in range(20):  # warm caches and imports
        ex.frame(q, qd, direction=d, scale=scale).readouts.html(scale)
    times = np.empty(args.moves)
    for k in range(args.moves):
        j = rng.integers(robot.n)  # one slider moves a step, as in a drag
        if rng.random() < 0.5:
            q[j] = np.clip(q[j] + rng.normal(0, 0.05), r[j, 0], r[j, 1])
        else:
            qd[j] = np.clip(qd[j] + rng.normal(0, 0.1), -2.0, 2.0)
        t0 = time.perf_counter()
        f = ex.frame(q, qd, direction=d, scale=scale)
        f.readouts.html(scale)
        times[k] = time.perf_counter() - t0
    ms = 1e3 * times
    p50, p95, p99 = np.percentile(ms, [50, 95, 99])
    print(
        f"{robot.name} (n={robot.n}, {len(visuals)} visual meshes): one slider move = "
        f"median {p50:.2f} ms, p95 {p95:.2f} ms, p99 {p99:.2f} ms, max {ms.max():.2f} ms "
        f"over {args.moves} moves; target < {TARGET_MS:g} ms (median): "
        f"{'met' if p50 < TARGET_MS else 'NOT met'}; load average {os.getloadavg()[0]:.1f} "
        f"on {os.cpu_count()} cores (the tails are other processes taking the core)"
    )
    if args.server:
        _bench_server(ex, robot, visuals, args, d, scale)
    return 0 if p50 < TARGET_MS else 1


def _bench_server(ex, robot, visuals, args, d, scale) -> None:
    """Time ExplorerApp._draw and the wire encoding of its batch (no page connected)."""
    import msgspec
    import zstandard

    from dynmanip.explore import ExplorerApp, load_meshes

    meshes = load_meshes(visuals)
    app = ExplorerApp(ex, host="127.0.0.1", port=0, meshes=meshes)
    queued = []
    ws = app.server._websock_server  # record what a move queues for the page
    original = ws.queue_message

    def record(message) -> None:
        queued.append(message)
        original(message)

    ws.queue_message = record
    zstd = zstandard.ZstdCompressor(level=1)
    rng = np.random.default_rng(args.seed)
    q = np.asarray(ex.presets[0].q, dtype=float)
    qd = np.zeros(robot.n)
    moves = min(args.moves, 500)
    draw, encode, sizes = np.empty(moves), np.empty(moves), np.empty(moves)
    try:
        for k in range(moves):
            qd[rng.integers(robot.n)] += rng.normal(0, 0.1)
            f = ex.frame(q, np.clip(qd, -2, 2), direction=d, scale=scale)
            queued.clear()
            t0 = time.perf_counter()
            app._draw(f, scale, None)
            t1 = time.perf_counter()
            buffers: list = []
            body = msgspec.msgpack.encode(
                {"messages": tuple(m.as_serializable_dict(buffers) for m in queued)}
            )
            wire = len(zstd.compress(body)) + sum(b.nbytes for b in buffers)
            t2 = time.perf_counter()
            draw[k], encode[k], sizes[k] = t1 - t0, t2 - t1, wire
    finally:
        app.close()
    print(
        f"server side of a move ({len(meshes)} meshes drawn): into the viser scene median "
        f"{1e3 * np.median(draw):.2f} ms (p95 {1e3 * np.percentile(draw, 95):.2f}), encoding "
        f"for the wire median {1e3 * np.median(encode):.2f} ms, {np.median(sizes) / 1e3:.1f} kB "
        f"per move, over {moves} moves"
    )


if __name__ == "__main__":
    raise SystemExit(main())
