"""Time of the work behind one slider move of ``dynmanip explore``, on the Panda.

One move = :meth:`dynmanip.explore.Explorer.frame` at the new state: the full
``dynmanip.analyze`` (dynamics terms, biases, polytope with vertices and facet
polygons, ellipsoids, r*, margin, directional capability) plus everything the
page draws of it (triangle meshes of the polytope, both ellipsoids and the
ball, the polytope's edges, the arrows, the readouts' HTML and the poses of
the URDF's visual meshes).  The states are a seeded random walk inside the
joint limits, as a drag produces them.  Target: under 5 ms per move (issue 13),
judged on the median; the 95th and 99th percentiles are printed beside it.

The page-side latency (the move reaching the browser's DOM) is measured by
``tests/test_explore_browser.py``.

Run (from the repository root)::

    PYTHONPATH=src python benchmarks/bench_explore.py [--moves 2000] [--robot panda]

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
    return 0 if p50 < TARGET_MS else 1


if __name__ == "__main__":
    raise SystemExit(main())
