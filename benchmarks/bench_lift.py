"""Case study C's policy search, seed by seed: success, final error, rollouts and wall time.

Runs ``dynmanip lift`` (the command a user runs, in a subprocess) once per seed
and prints one row per seed: whether the policy meets the success criterion,
the largest angle error and joint speed over the last second, the rollouts
spent (and when the criterion was first met), the wall time and the time per
rollout, then the machine (CPU, cores, load average before and after) so that
numbers from a shared machine can be told apart.

Run (from the repository root)::

    PYTHONPATH=src python benchmarks/bench_lift.py --seeds 1-10

``--jobs J`` runs J seeds at once (each with ``--workers W`` processes); the
wall times in docs/case-c.md are measured with ``--jobs 2 --workers 1`` (one
core per seed).  ``--motion`` adds the paper's features of each learned lift,
``--method`` picks the search method, ``--keep DIR`` keeps each seed's output
folder, ``--json``/``--from-json`` save the rows and re-print (and re-draw)
from them.  Not part of the test suite.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path


def _seeds(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out += list(range(int(lo), int(hi or lo) + 1))
    return out


def _cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _load() -> str:
    try:
        return " ".join(f"{x:.1f}" for x in os.getloadavg())
    except OSError:
        return "n/a"


def _run(seed: int, args, tmp: Path) -> dict:
    out = tmp / f"seed{seed}"
    cmd = [
        "nice", "-n", str(args.nice), sys.executable, "-m", "dynmanip", "lift",
        "--payload", f"{args.payload:g}", "--seed", str(seed), "--out", str(out),
        "--workers", str(args.workers), "--quiet",
    ]  # fmt: skip
    if args.budget is not None:
        cmd += ["--budget", str(args.budget)]
    if args.method is not None:
        cmd += ["--method", args.method]
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        return {"seed": seed, "error": proc.stderr.strip().splitlines()[-1:], "wall_s": wall}
    data = json.loads((out / "policy.json").read_text())
    moves = motion(out / "policy.json") if args.motion and data["success"] else None
    learn = data["learning"]
    with (out / "learning_curve.csv").open() as fh:
        curve = list(csv.DictReader(fh))
    return {
        "curve": ([float(r["rollouts"]) for r in curve], [float(r["best_cost"]) for r in curve]),
        "stage": ([float(r["rollouts"]) for r in curve], [float(r["payload_kg"]) for r in curve]),
        "lifted": max(learn.get("lifted_kg") or [0.0]),
        "seed": seed,
        "success": data["success"],
        "error_deg": data["hold_max_angle_error_deg"],
        "speed": data["hold_max_speed_rad_s"],
        "rollouts": learn["evaluations"],
        "first_success": learn["first_success_at"],
        "search_s": learn["wall_time_s"],
        "wall_s": wall,
        "upright_s": data["time_upright_s"],
        "motion": moves,
    }


def motion(policy_path: Path) -> dict:
    """The paper's features in a learned lift: when all actuators first sit at their limits,
    the kick (peak |x_vel|: its time and its direction from vertical) and the time upright."""
    from dynmanip.lift import SwitchingPDPolicy
    from dynmanip.studies.case_c import events, simulate_lift

    study = simulate_lift(SwitchingPDPolicy.from_json(policy_path))
    ev = events(study)
    limits = ev["all_at_limits"]
    return {
        "all_at_limits_s": None if limits is None else limits["t"],
        "kick_s": ev["kick"]["t"],
        "kick_from_vertical_deg": ev["kick"]["x_vel_angle_from_vertical_deg"],
        "kick_x_vel": ev["kick"]["x_vel_norm"],
        "upright_s": study.success.time_upright,
    }


def print_motion(rows: list[dict]) -> None:
    print("| seed | all actuators at limits (s) | kick (s) | kick from vertical (deg) "
          "| peak x_vel (m/s^2) | upright from (s) |")  # fmt: skip
    print("|---|---|---|---|---|---|")
    for r in rows:
        m = r.get("motion")
        if not m:
            continue
        lim = "-" if m["all_at_limits_s"] is None else f"{m['all_at_limits_s']:.3f}"
        up = "-" if m["upright_s"] is None else f"{m['upright_s']:.2f}"
        print(
            f"| {r['seed']} | {lim} | {m['kick_s']:.3f} | {m['kick_from_vertical_deg']:.0f} | "
            f"{m['kick_x_vel']:.0f} | {up} |"
        )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="1-10", help="seeds, e.g. 1-10 or 1,4,7 (1-10)")
    parser.add_argument("--payload", type=float, default=6.5, help="payload in kg (6.5)")
    parser.add_argument("--budget", type=int, default=None, help="rollouts (the CLI's default)")
    parser.add_argument("--jobs", type=int, default=1, help="seeds run at once (1)")
    parser.add_argument("--method", default=None, help="search method (the CLI's default)")
    parser.add_argument(
        "--nice", type=int, default=5, help="niceness of the searches (5: the machine is shared)"
    )
    parser.add_argument(
        "--workers", type=int, default=os.cpu_count() or 1, help="processes per seed (all cores)"
    )
    parser.add_argument("--json", default=None, help="also write the rows to this file")
    parser.add_argument(
        "--keep", default=None, help="write each seed's output folder under this folder"
    )
    parser.add_argument(
        "--motion",
        action="store_true",
        help="also simulate each successful policy and print the paper's features of its motion",
    )
    parser.add_argument(
        "--figure", default=None, help="also draw the learning curves over the seeds (PNG)"
    )
    parser.add_argument(
        "--from-json",
        default=None,
        help="no searches: print the table and draw the figure from a --json file of a run",
    )
    args = parser.parse_args(argv)
    if args.from_json:
        rows = json.loads(Path(args.from_json).read_text())
    else:
        rows = _run_all(args)
    _print(rows, args)
    if args.figure:
        _figure(rows, args)
    if args.json and not args.from_json:
        Path(args.json).write_text(json.dumps(rows, indent=2))
    return 0 if all(r.get("success") for r in rows) else 1


def _run_all(args) -> list[dict]:
    seeds = _seeds(args.seeds)
    load_before = _load()
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp, ThreadPoolExecutor(args.jobs) as pool:
        where = Path(args.keep) if args.keep else Path(tmp)
        where.mkdir(parents=True, exist_ok=True)
        rows = list(pool.map(lambda s: _run(s, args, where), seeds))
    run = {
        "total_s": time.perf_counter() - t0,
        "machine": f"{_cpu()}, {os.cpu_count()} logical cores, {platform.system()} "
        f"{platform.release()}, Python {platform.python_version()}",
        "load_before": load_before,
        "load_after": _load(),
        "header": f"dynmanip lift --payload {args.payload:g}"
        + (f" --method {args.method}" if args.method else "")
        + ", budget "
        f"{args.budget or 'default'}, {args.workers} worker(s) per seed, {args.jobs} seed(s) "
        "at a time",
    }
    for r in rows:
        r["run"] = run
    return rows


def _print(rows: list[dict], args) -> None:
    run = rows[0]["run"]
    print(run["header"])
    print("| seed | success | max error (deg) | max speed (rad/s) | rollouts | first success "
          "| wall (s) | ms/rollout | upright from (s) | heaviest lifted (kg) |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        if "error" in r:
            msg = " ".join(r["error"])
            print(f"| {r['seed']} | error: {msg} | | | | | {r['wall_s']:.0f} | | |")
            continue
        per = 1000 * r["search_s"] / r["rollouts"]
        up = "-" if r["upright_s"] is None else f"{r['upright_s']:.2f}"
        print(
            f"| {r['seed']} | {'yes' if r['success'] else 'NO'} | {r['error_deg']:.2f} | "
            f"{r['speed']:.3f} | {r['rollouts']} | {r['first_success'] or '-'} | "
            f"{r['wall_s']:.0f} | {per:.1f} | {up} | {r['lifted']:g} |"
        )
    ok = [r for r in rows if r.get("success")]
    walls = sorted(r["wall_s"] for r in rows)
    print(
        f"{len(ok)}/{len(rows)} seeds succeed; wall time median {walls[len(walls) // 2]:.0f} s, "
        f"max {walls[-1]:.0f} s; total {run['total_s']:.0f} s"
    )
    print(
        f"machine: {run['machine']}; load average before {run['load_before']}, after "
        f"{run['load_after']}"
    )
    if any(r.get("motion") for r in rows):
        print_motion(rows)


def _figure(rows: list[dict], args) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from dynmanip.plotting import plot_learning_curves

    done = [r for r in rows if "curve" in r]
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 3.8))
    plot_learning_curves([r["curve"] for r in done], ax=a)
    a.set_title("(a) best search cost so far")
    # (b) the share of seeds whose search has met the criterion, against rollouts
    top = max(r["rollouts"] for r in done)
    grid = np.linspace(0, top, 400)
    firsts = [r["first_success"] for r in done]
    share = [np.mean([f is not None and f <= g for f in firsts]) for g in grid]
    b.step(grid, 100 * np.array(share), where="post", color="C0")
    b.set_xlabel("rollouts")
    b.set_ylabel("seeds that met the criterion (%)")
    b.set_ylim(0, 105)
    b.grid(alpha=0.3)
    b.set_title(f"(b) seeds lifting {args.payload:g} kg within 3 deg, 0.2 rad/s")
    fig.suptitle(f"lift search, {len(done)} seeds, {rows[0]['run']['header']}", fontsize=9)
    fig.tight_layout()
    fig.savefig(args.figure, dpi=120)


if __name__ == "__main__":
    raise SystemExit(main())
