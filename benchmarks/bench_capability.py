"""States per second of the full capability analysis: batched, single-state, and the peer path.

"Full analysis" = dynamics terms (M, C, G, J, J_dot qd) + biases x_vel, x_grav +
acceleration polytope facets + r* + the dynamic manipulability ellipsoid, at
seeded random states within the joint limits moving at |qd| = 1 rad/s.

Three paths, in one run, on one core:

* ``batched``  -- ``dynmanip.analyze_batch(robot, Q, QD)``;
* ``single``   -- ``dynmanip.analyze(robot, q, qd)`` in a Python loop (which
  also gives the facets, the gravity-only ellipsoid and, when asked for, the
  vertices and the kinematic ellipsoid);
* ``peer``     -- what a user would write today: pinocchio terms in a loop,
  ``pycapacity.robot.acceleration_polytope(J, M, t_max, t_min, t_bias=C + G)``,
  the J_dot qd shift of its H-representation and vertices, r* = the smallest
  facet distance ``d_i / |H_i|`` (0 when negative), and
  ``pycapacity.robot.acceleration_ellipsoid(J, M, t_max)``.

Each path is timed ``--repeat`` times over its own number of states and the best
time is kept (the machine may be shared).  The three paths' r* are checked to
agree before anything is printed.

Run (from the repository root)::

    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE PYTHONPATH=src \\
        python benchmarks/bench_capability.py

Not part of the test suite.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one core, set before numpy loads its BLAS

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402

import numpy as np  # noqa: E402

TARGETS = {"batched": 100.0, "single": 20.0}  # x the peer path, on the Panda


def _states(robot, count: int, seed: int):
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(robot.q_min), robot.q_min, -np.pi)
    hi = np.where(np.isfinite(robot.q_max), robot.q_max, np.pi)
    Q = rng.uniform(lo, hi, (count, robot.n))
    QD = rng.normal(size=(count, robot.n))
    return Q, QD / np.linalg.norm(QD, axis=1)[:, None]


def _peer_path(robot):
    """pinocchio + pycapacity, as a user would combine them (no dynmanip geometry)."""
    import pinocchio as pin

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from pycapacity.robot import acceleration_ellipsoid, acceleration_polytope

    model, fid = robot.pinocchio_model, robot.frame_id
    data = model.createData()
    axes = list(robot.axes)
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    zeros = np.zeros(robot.n)
    t_max, t_min = robot.tau_max, robot.tau_min

    def one(q, qd):
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        bias = np.array(pin.nonLinearEffects(model, data, q, qd))  # C + G
        J = pin.computeFrameJacobian(model, data, q, fid, lwa)[:3][axes]
        pin.forwardKinematics(model, data, q, qd, zeros)
        jdq = pin.getFrameClassicalAcceleration(model, data, fid, lwa).linear[axes]
        poly = acceleration_polytope(J, M, t_max, t_min, t_bias=bias)
        d = poly.d.ravel() + poly.H @ jdq
        poly.vertices = poly.vertices + jdq[:, None]
        radius = max(0.0, float(np.min(d / np.linalg.norm(poly.H, axis=1))))
        acceleration_ellipsoid(J, M, t_max)
        return radius

    return one


def _time(fn, repeat: int) -> tuple[float, object]:
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def bench_robot(name: str, counts: dict[str, int], repeat: int, seed: int) -> dict:
    from dynmanip import analyze, analyze_batch, load_robot

    robot = load_robot(name)
    Q, QD = _states(robot, max(counts.values()), seed)
    peer = _peer_path(robot)
    nb, ns, npeer = counts["batched"], counts["single"], counts["peer"]
    analyze_batch(robot, Q[:64], QD[:64])  # warm caches and imports
    analyze(robot, Q[0], QD[0])
    peer(Q[0], QD[0])

    t_b, res = _time(lambda: analyze_batch(robot, Q[:nb], QD[:nb]), repeat)
    t_s, single = _time(lambda: [analyze(robot, Q[i], QD[i]) for i in range(ns)], repeat)
    t_p, peer_r = _time(lambda: [peer(Q[i], QD[i]) for i in range(npeer)], repeat)

    # the paths compute the same thing (r* where the origin is inside the polytope)
    k = min(ns, npeer)
    r_single = np.array([a.radius for a in single[:k]])
    np.testing.assert_allclose(res.radius[:k], r_single, atol=1e-9)
    np.testing.assert_allclose(np.array(peer_r[:k]), r_single, rtol=1e-6, atol=1e-6)

    rate = {"batched": nb / t_b, "single": ns / t_s, "peer": npeer / t_p}
    return {
        "robot": name,
        "n": robot.n,
        "m": robot.m,
        "states": {"batched": nb, "single": ns, "peer": npeer},
        "states_per_second": rate,
        "us_per_state": {k: 1e6 / v for k, v in rate.items()},
        "ratio_to_peer": {k: rate[k] / rate["peer"] for k in ("batched", "single")},
        "non_generic_states": int(np.sum(~res.generic)),
    }


def machine() -> dict:
    import pinocchio

    info = {
        "cpu": _cpu_name(),
        "cores_visible": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "pinocchio": pinocchio.__version__,
        "OPENBLAS_CORETYPE": os.environ.get("OPENBLAS_CORETYPE", "(unset)"),
    }
    try:
        from importlib.metadata import version

        info["pycapacity"] = version("pycapacity")
    except Exception:  # pragma: no cover - informational only
        info["pycapacity"] = "?"
    try:
        from threadpoolctl import threadpool_info

        info["blas"] = [
            f"{p.get('internal_api')} {p.get('version')} {p.get('architecture')} "
            f"threads={p.get('num_threads')}"
            for p in threadpool_info()
        ]
    except ImportError:
        info["blas"] = "threadpoolctl not installed"
    try:
        info["load_average_1min"] = os.getloadavg()[0]
    except OSError:  # pragma: no cover
        pass
    return info


def _cpu_name() -> str:
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "?"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", default="chiacchio3,panda")
    parser.add_argument("--batched", type=int, default=20000, help="states for the batched path")
    parser.add_argument("--single", type=int, default=2000, help="states for analyze()")
    parser.add_argument("--peer", type=int, default=300, help="states for the peer path")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", default=None, help="also write the results to this file")
    args = parser.parse_args(argv)
    counts = {"batched": args.batched, "single": args.single, "peer": args.peer}
    info = machine()
    results = [bench_robot(r, counts, args.repeat, args.seed) for r in args.robots.split(",")]

    print("machine:", json.dumps(info))
    print()
    cols = zip(("states", "states/s", "us/state", "x peer"), (7, 11, 10, 8))
    head = f"{'robot':<11} {'path':<8} " + " ".join(f"{c:>{w}}" for c, w in cols)
    print(head)
    print("-" * len(head))
    for r in results:
        for path in ("batched", "single", "peer"):
            rate = r["states_per_second"][path]
            ratio = r["ratio_to_peer"].get(path, 1.0)
            print(
                f"{r['robot']:<11} {path:<8} {r['states'][path]:>7} {rate:>11.0f} "
                f"{1e6 / rate:>10.1f} {ratio:>8.1f}"
            )
    print()
    for r in results:
        if r["robot"] != "panda":
            continue
        for path, target in TARGETS.items():
            got = r["ratio_to_peer"][path]
            verdict = "met" if got >= target else f"MISSED by {target / got:.2f}x"
            print(f"target panda {path} >= {target:g}x peer: {got:.1f}x -> {verdict}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"machine": info, "results": results}, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
