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

The compiled kernel (``dynmanip.analysis._kernel``) is used from the first state
(``compiled_policy("always")``): the steady state of a long loop, a trajectory or a
sweep, which load it after their first 2048 states under the default policy.

Each path is timed ``--repeat`` times over its own number of states and the best
time is kept (the machine may be shared); by default the clock is this
process's CPU time (``--clock cpu``: time spent waiting for a shared core does
not count, for any path), ``--clock wall`` measures wall time.  The three
paths' r* are checked to agree before anything is printed.

Beside the three paths it prints, for the Panda:

* the **dynamics floor**: pinocchio's own terms per state called from Python
  (the peer's five pinocchio calls, nothing converted) and in C++
  (``abaInParallel`` over a stack, one thread);
* the **profile** of the batched path on one chunk: where a state's time goes
  (pinocchio terms, the mass-matrix check, the ``J M^-1`` solve, the SVD, the
  zonotope facets, ...);
* the **multicore** rate: ``analyze_batch`` in one and in two worker processes
  at once (wall time), and the speed-up;
* each target (``TARGETS``) met, or missed by how much.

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

TARGETS = {"batched": 200.0, "single": 40.0}  # x the peer path, on the Panda (issue 15)
CLOCKS = {"cpu": time.process_time, "wall": time.perf_counter}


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


def _time(fn, repeat: int, clock=time.process_time) -> tuple[float, object]:
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = clock()
        out = fn()
        best = min(best, clock() - t0)
    return best, out


def dynamics_floor(robot, Q, QD, repeat: int, clock) -> dict:
    """Microseconds per state of pinocchio's own terms, from Python and in C++."""
    import pinocchio as pin

    model, fid = robot.pinocchio_model, robot.frame_id
    data = model.createData()
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    zeros = np.zeros(robot.n)

    def python_loop():
        for q, qd in zip(Q, QD):
            pin.crba(model, data, q)
            pin.nonLinearEffects(model, data, q, qd)
            pin.computeFrameJacobian(model, data, q, fid, lwa)
            pin.forwardKinematics(model, data, q, qd, zeros)
            pin.getFrameClassicalAcceleration(model, data, fid, lwa)

    pool = pin.ModelPool(model, 1)
    QT, QDT = Q.T.copy(order="F"), QD.T.copy(order="F")
    out = np.empty_like(QT)
    t_py, _ = _time(python_loop, repeat, clock)
    t_cpp, _ = _time(
        lambda: pin.abaInParallel(1, pool, QT, QDT, np.zeros_like(QT), out), repeat, clock
    )
    N = len(Q)
    return {"pinocchio_python": 1e6 * t_py / N, "aba_cpp": 1e6 * t_cpp / N}


def profile(robot, Q, QD, repeat: int, clock) -> dict:
    """Microseconds per state of each step of the batched path on one chunk of ``len(Q)`` states.

    ``batched``: the steps of ``analyze_batch`` (the compiled common case of a 3-D
    task); ``numpy``: the numpy kernel's steps on the same chunk, as it runs for the
    states the compiled case hands it (degenerate polytopes, zero acceleration
    outside); ``single``: the steps of one ``analyze()`` call (its fixed costs).
    """
    from dynmanip import _linalg, analyze
    from dynmanip._validation import check_joint_vector, check_mass_matrix
    from dynmanip.analysis._api import _actuation, _batch, _single
    from dynmanip.analysis._kernel import compiled_kernel, evaluate
    from dynmanip.capability import margin_batch, polytope_generators, range_failure
    from dynmanip.dynamics import acceleration_map, gravity_bias_from_map, velocity_bias_from_map
    from dynmanip.ellipsoid import principal_axes
    from dynmanip.robot import actuators_of, radius_units, torque_limits
    from dynmanip.zonotope import zonotope_batch

    lo, hi = torque_limits(robot)
    N = len(Q)
    out = {"batched": {}, "numpy": {}, "single": {}}

    def step(part, name, fn, count=N, times=1):
        t, value = _time(lambda: [fn() for _ in range(times)][-1], repeat, clock)
        out[part][name] = 1e6 * t / (count * times)
        return value

    terms = step(
        "batched", "terms (pinocchio, Robot.batch_terms)", lambda: robot.batch_terms(Q, QD)
    )
    kernel = compiled_kernel()
    if kernel is not None:
        args = (terms.M, terms.J, terms.C, terms.G, terms.jdot_qdot, lo, hi)
        step(
            "batched",
            "compiled kernel (M check .. facets, r*)",
            lambda: kernel.evaluate_generic(*args),
        )
    ev = _time(lambda: evaluate(terms, lo, hi, own_terms=True), repeat, clock)[0]
    done = sum(v for k, v in out["batched"].items() if not k.startswith("terms"))
    out["batched"]["assembly (polytope batch, numpy states)"] = max(0.0, 1e6 * ev / N - done)
    total = _time(lambda: _batch(terms, lo, hi, None, robot.name, True), repeat, clock)[0]
    out["batched"]["result objects, checks (the rest)"] = max(0.0, 1e6 * (total - ev) / N)

    step("numpy", "mass-matrix check (Cholesky)", lambda: check_mass_matrix(terms.M))
    JMinv = step("numpy", "J M^-1 (batched solve)", lambda: acceleration_map(terms.J, terms.M))

    def biases():
        x_vel = velocity_bias_from_map(JMinv, terms.C, terms.jdot_qdot)
        x_grav = gravity_bias_from_map(JMinv, terms.G)
        gens, center = polytope_generators(JMinv, lo, hi, x_vel + x_grav)
        range_failure(gens, center, x_vel, x_grav)
        return gens, center

    gens, center = step("numpy", "biases, generators, range check", biases)
    U, s = step("numpy", "SVD (rank, ellipsoid)", lambda: _linalg.left_singular(gens))
    step("numpy", "ellipsoid axes", lambda: principal_axes(U, s))
    P = step("numpy", "zonotope facets", lambda: zonotope_batch(gens, center, svd=(U, s)))
    step("numpy", "r* (margin)", lambda: margin_batch(P))

    q, qd, reps = Q[0], QD[0], 2000
    units, act = radius_units(robot), actuators_of(robot)

    def checks():
        return check_joint_vector("q", q, robot), check_joint_vector("qd", qd, robot)

    step("single", "input checks", checks, 1, reps)
    one = step(
        "single",
        "terms of one state",
        lambda: robot.batch_terms(q[None], qd[None], check_input=False),
        1,
        reps,
    )
    a = step(
        "single",
        "actuators (limits, speed flags)",
        lambda: _actuation(act, one.qd, lo, hi),
        1,
        reps,
    )
    res = step(
        "single",
        "kernel on a stack of one",
        lambda: evaluate(one, lo, hi, own_terms=True),
        1,
        reps,
    )
    t0 = one[0]
    step(
        "single",
        "result objects",
        lambda: _single(res, t0, robot.name, None, a, units, robot.task_axes),
        1,
        reps,
    )
    whole = _time(lambda: [analyze(robot, q, qd) for _ in range(reps)], repeat, clock)[0]
    out["single"]["the rest (calls, one state's slices)"] = max(
        0.0, 1e6 * whole / reps - sum(out["single"].values())
    )
    return out


def _rate_in_worker(name: str, count: int, seed: int, repeat: int) -> float:
    """Wall seconds of ``analyze_batch`` on ``count`` states (run in a worker process)."""
    from dynmanip import analyze_batch, load_robot
    from dynmanip.analysis._kernel import compiled_policy

    compiled_policy("always")
    robot = load_robot(name)
    Q, QD = _states(robot, count, seed)
    analyze_batch(robot, Q[:64], QD[:64])
    return _time(lambda: analyze_batch(robot, Q, QD), repeat, time.perf_counter)[0]


def multicore(name: str, count: int, seed: int, repeat: int, workers: int = 2) -> dict:
    """States per second of ``analyze_batch`` in one worker process, then ``workers`` at once."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    rates = {}
    for k in (1, workers):
        with ProcessPoolExecutor(k, mp_context=mp.get_context("spawn")) as pool:
            jobs = [pool.submit(_rate_in_worker, name, count, seed + i, repeat) for i in range(k)]
            seconds = [j.result() for j in jobs]
        rates[k] = sum(count / t for t in seconds)  # each worker's best run, all at once
    return {
        "states": count,
        "workers": workers,
        "one_process_states_per_second": rates[1],
        "states_per_second": rates[workers],
        "speedup": rates[workers] / rates[1],
    }


def bench_robot(name: str, counts: dict[str, int], repeat: int, seed: int, clock) -> dict:
    from dynmanip import analyze, analyze_batch, load_robot
    from dynmanip.analysis._kernel import compiled_policy

    compiled_policy("always")  # the steady state (see the module docstring)

    robot = load_robot(name)
    Q, QD = _states(robot, max(counts.values()), seed)
    peer = _peer_path(robot)
    nb, ns, npeer = counts["batched"], counts["single"], counts["peer"]
    analyze_batch(robot, Q[:64], QD[:64])  # warm caches and imports
    analyze(robot, Q[0], QD[0])
    peer(Q[0], QD[0])

    t_b, res = _time(lambda: analyze_batch(robot, Q[:nb], QD[:nb]), repeat, clock)
    t_s, single = _time(lambda: [analyze(robot, Q[i], QD[i]) for i in range(ns)], repeat, clock)
    t_p, peer_r = _time(lambda: [peer(Q[i], QD[i]) for i in range(npeer)], repeat, clock)

    # the paths compute the same thing (r* where the origin is inside the polytope)
    k = min(ns, npeer)
    r_single = np.array([a.radius for a in single[:k]])
    np.testing.assert_allclose(res.radius[:k], r_single, atol=1e-9)
    np.testing.assert_allclose(np.array(peer_r[:k]), r_single, rtol=1e-6, atol=1e-6)

    rate = {"batched": nb / t_b, "single": ns / t_s, "peer": npeer / t_p}
    extra = {}
    if name == "panda":
        from dynmanip.analysis._kernel import KERNEL_STATES  # the stack the kernel runs on

        chunk = Q[: min(nb, KERNEL_STATES)], QD[: min(nb, KERNEL_STATES)]
        extra["floor_us_per_state"] = dynamics_floor(robot, *chunk, repeat, clock)
        extra["profile_us_per_state"] = profile(robot, *chunk, repeat, clock)
    return {
        **extra,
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
    parser.add_argument("--clock", choices=sorted(CLOCKS), default="cpu")
    parser.add_argument(
        "--multicore", type=int, default=8192, help="states per worker process (0: skip)"
    )
    parser.add_argument("--json", default=None, help="also write the results to this file")
    args = parser.parse_args(argv)
    counts = {"batched": args.batched, "single": args.single, "peer": args.peer}
    info = machine()
    info["clock"] = args.clock
    clock = CLOCKS[args.clock]
    results = [
        bench_robot(r, counts, args.repeat, args.seed, clock) for r in args.robots.split(",")
    ]
    cores = None
    if args.multicore and "panda" in args.robots.split(","):
        cores = multicore("panda", args.multicore, args.seed, args.repeat)
    info["load_average_1min_after"] = os.getloadavg()[0]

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
    for r in results:
        if r["robot"] == "panda":
            _report_panda(r, cores)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"machine": info, "results": results, "multicore": cores}, fh, indent=2)
    return 0


def _report_panda(r: dict, cores: dict | None) -> None:
    us = r["us_per_state"]
    floor = r["floor_us_per_state"]
    print()
    print("panda, dynamics floor (us/state):")
    print(f"  pinocchio's terms called from Python   {floor['pinocchio_python']:7.2f}")
    print(f"  abaInParallel in C++ (one thread)      {floor['aba_cpp']:7.2f}")
    ratio = us["batched"] / floor["pinocchio_python"]
    print(f"  batched analysis / the Python floor    {ratio:7.2f}x")
    print()
    titles = {
        "batched": "panda, profile of the batched path on one chunk (us/state):",
        "numpy": "panda, the numpy kernel's steps on the same chunk (the states the compiled case "
        "hands it; us/state):",
        "single": "panda, profile of one analyze() call (us):",
    }
    for part, title in titles.items():
        print(title)
        steps = r["profile_us_per_state"][part]
        total = sum(steps.values())
        for name, t in steps.items():
            print(f"  {name:<42} {t:6.2f}  {100 * t / total:4.0f} %")
        print(f"  {'sum':<42} {total:6.2f}")
        print()
    if cores is not None:
        print()
        print(
            f"panda, multicore (wall time, {cores['states']} states per process): "
            f"1 process {cores['one_process_states_per_second']:.0f} states/s, "
            f"{cores['workers']} processes {cores['states_per_second']:.0f} states/s, "
            f"speed-up {cores['speedup']:.2f}x"
        )
    print()
    for path, target in TARGETS.items():
        got = r["ratio_to_peer"][path]
        if got >= target:
            verdict = "met"
        else:
            need = us["peer"] / target
            verdict = (
                f"MISSED by {target / got:.2f}x (needs {need:.1f} us/state, takes {us[path]:.1f})"
            )
        print(f"target panda {path} >= {target:g}x peer: {got:.1f}x -> {verdict}")


if __name__ == "__main__":
    raise SystemExit(main())
