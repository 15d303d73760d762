"""Peak memory and wall time of the analysis of long spatial chains (issue 10).

For each n (default 25, 50, 100, 200), in a fresh subprocess so that the peak
resident set size belongs to that n alone:

* ``core``    -- the zonotope of 3 x n random generators (``J M^-1 L`` of a
  random J, M), facets, vertices, facet polygons and the signed margin;
* ``analyze`` -- ``dynmanip.analyze`` of an n-joint spatial chain (a URDF
  written to a temporary directory: revolute joints about z, y, x in turn,
  the 3-D tip position as the task) and its polytope's vertices, facet
  polygons and ``to_dict``;
* ``batch``   -- ``dynmanip.analyze_batch`` of 8 states of that chain with
  ``facets=False``.

Memory is reported three ways: the tracemalloc peak of the measured calls
(Python and numpy allocations only), the process's peak RSS
(``resource.getrusage``), and the RSS before the analyze pass (interpreter,
numpy, pinocchio and the robot's pinocchio Data, which for n joints holds
O(n^3) values of its own).  The last columns give the growth of the
tracemalloc peak from n/2 to n: about 4 for O(n^2) memory (8 for O(n^3)) once
the work arrays, bounded by ``BLOCK`` values (8 MB each), no longer dominate --
``--block 4096`` shows the O(n^2) part from small n on.

Run (from the repository root)::

    PYTHONPATH=src python benchmarks/memory_many_joints.py [--n 25,50,100,200] [--block B]
        [--json FILE]

Not part of the test suite.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
import tracemalloc

_AXES = ("0 0 1", "0 1 0", "1 0 0")


def chain_urdf(n: int) -> str:
    """URDF text of an n-joint spatial chain 1 m long, end-effector frame ``tip``."""
    length, mass = 1.0 / n, 1.0 / n
    parts = ['<?xml version="1.0"?>', f'<robot name="chain{n}">', '<link name="l0"/>']
    for i in range(n):
        x = length if i else 0.0
        parts.append(
            f'<joint name="j{i}" type="revolute"><parent link="l{i}"/>'
            f'<child link="l{i + 1}"/><origin xyz="{x} 0 0" rpy="0 0 0"/>'
            f'<axis xyz="{_AXES[i % 3]}"/>'
            f'<limit lower="-3" upper="3" effort="{10 + i % 7}" velocity="3"/></joint>'
        )
        parts.append(
            f'<link name="l{i + 1}"><inertial><origin xyz="{length / 2} 0 0" rpy="0 0 0"/>'
            f'<mass value="{mass}"/><inertia ixx="{1e-4 * mass}" ixy="0" ixz="0" '
            f'iyy="{1e-3 * mass}" iyz="0" izz="{1e-3 * mass}"/></inertial></link>'
        )
    parts.append(
        f'<joint name="tip_joint" type="fixed"><parent link="l{n}"/><child link="tip"/>'
        f'<origin xyz="{length} 0 0"/></joint>'
    )
    parts.append('<link name="tip"/></robot>')
    return "\n".join(parts)


def _rss_mb() -> float:
    import resource

    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / 1024.0 if sys.platform != "darwin" else peak / 2**20  # KiB on Linux


def _measure(run) -> tuple[float, float]:
    """(wall seconds, tracemalloc peak MB) of ``run()``."""
    tracemalloc.start()
    start = time.perf_counter()
    try:
        run()
        return time.perf_counter() - start, tracemalloc.get_traced_memory()[1] / 1e6
    finally:
        tracemalloc.stop()


def _one(n: int, block: int | None) -> dict:
    """Measure one n (in this process)."""
    import numpy as np

    import dynmanip as dm
    from dynmanip.capability import signed_margin
    from dynmanip.zonotope import _zonohedron, zonotope

    if block is not None:
        _zonohedron.BLOCK = block

    rng = np.random.default_rng(n)
    out: dict = {"n": n}

    # core: random J (3, n) and SPD M (n, n)
    J = rng.normal(size=(3, n))
    A = rng.normal(size=(n, n))
    M = A @ A.T + n * np.eye(n)
    G = J @ np.linalg.inv(M) * 10.0
    _ = zonotope(G[:, :6], np.zeros(3)).vertices  # imports and caches outside the measurement

    def core():
        z = zonotope(G, [0.01, 0.0, 0.0])
        z.vertices, z.faces, signed_margin(z)
        out["core_vertices"] = len(z.vertices)

    out["core_s"], out["core_mb"] = _measure(core)

    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, f"chain{n}.urdf")
        with open(path, "w") as fh:
            fh.write(chain_urdf(n))
        robot = dm.Robot.from_urdf(path, "tip")
        q = rng.uniform(-0.5, 0.5, n)
        qd = 0.1 * rng.normal(size=n)
        t0 = time.perf_counter()
        robot.batch_terms(q[None], qd[None])  # pinocchio's Data for this thread, created once
        out["terms_first_s"] = time.perf_counter() - t0
        out["rss_before_mb"] = _rss_mb()

        def analyze():
            a = dm.analyze(robot, q, qd)
            P = a.polytope
            P.vertices, P.faces, a.to_dict()
            out.update(
                analyze_vertices=len(P.vertices), analyze_facets=len(P.normals), radius=a.radius
            )

        out["analyze_s"], out["analyze_mb"] = _measure(analyze)
        Q = q + 0.01 * rng.normal(size=(8, n))
        QD = np.tile(qd, (8, 1))

        def batch():
            dm.analyze_batch(robot, Q, QD, facets=False)

        out["batch8_s"], out["batch8_mb"] = _measure(batch)
    out["rss_peak_mb"] = _rss_mb()
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n", default="25,50,100,200", help="joint counts, comma-separated")
    parser.add_argument(
        "--block",
        type=int,
        help="values per work array of the facet construction (default: the library's, 2^20)",
    )
    parser.add_argument("--json", help="also write the results to this file")
    parser.add_argument("--one", type=int, help=argparse.SUPPRESS)  # the subprocess
    args = parser.parse_args(argv)
    if args.one is not None:
        print(json.dumps(_one(args.one, args.block)))
        return 0
    rows = []
    extra = [] if args.block is None else ["--block", str(args.block)]
    for n in (int(v) for v in args.n.split(",")):
        done = subprocess.run(
            [sys.executable, __file__, "--one", str(n), *extra],
            check=True,
            capture_output=True,
            text=True,
        )
        rows.append(json.loads(done.stdout.strip().splitlines()[-1]))
    head = (
        f"{'n':>4} {'vertices':>8} {'facets':>7} | {'core s':>7} {'core MB':>8} | "
        f"{'analyze s':>9} {'analyze MB':>10} {'8 states s':>10} {'8 states MB':>11} | "
        f"{'RSS before':>10} {'RSS peak':>9} | {'x core':>6} {'x analyze':>9}"
    )
    print(head)
    print("-" * len(head))
    for i, r in enumerate(rows):
        prev = rows[i - 1] if i and rows[i - 1]["n"] * 2 == r["n"] else None
        growth = (
            f"{r['core_mb'] / prev['core_mb']:6.1f} {r['analyze_mb'] / prev['analyze_mb']:9.1f}"
            if prev
            else f"{'':6} {'':9}"
        )
        print(
            f"{r['n']:4d} {r['analyze_vertices']:8d} {r['analyze_facets']:7d} | "
            f"{r['core_s']:7.2f} {r['core_mb']:8.1f} | "
            f"{r['analyze_s']:9.2f} {r['analyze_mb']:10.1f} {r['batch8_s']:10.2f} "
            f"{r['batch8_mb']:11.1f} | {r['rss_before_mb']:10.0f} {r['rss_peak_mb']:9.0f} | "
            f"{growth}"
        )
    print(
        "\nMB: tracemalloc peaks of the calls (Python and numpy); RSS in MB of the whole "
        "process (before: interpreter, pinocchio and the robot's Data)."
    )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
