"""Run ``benchmarks/bench_capability.py`` of two git revisions, interleaved, in one run.

Each revision is checked out into a temporary git worktree and its own
benchmark script is run against its own ``src/`` (so the two can have
different APIs); the runs alternate ``--rounds`` times so that a machine whose
speed drifts treats both alike, and the best figure of each is kept.

    python benchmarks/compare_revisions.py BEFORE AFTER [--rounds 3] [-- BENCH-ARGS]

e.g. ``python benchmarks/compare_revisions.py HEAD~1 HEAD -- --robots panda``.
``AFTER`` may be ``WORKTREE`` for the uncommitted working tree.  Not part of
the test suite.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _checkout(rev: str, where: Path) -> Path:
    if rev == "WORKTREE":
        return ROOT
    subprocess.run(
        ["git", "-C", str(ROOT), "worktree", "add", "--detach", "--force", str(where), rev],
        check=True,
        capture_output=True,
    )
    return where


def _run(tree: Path, bench_args: list[str]) -> dict:
    with tempfile.NamedTemporaryFile(suffix=".json", delete=False) as fh:
        out = fh.name
    env = {k: v for k, v in os.environ.items() if not k.startswith("OPENBLAS_")}
    env["PYTHONPATH"] = str(tree / "src")
    subprocess.run(
        [sys.executable, str(tree / "benchmarks" / "bench_capability.py"), *bench_args]
        + ["--json", out],
        check=True,
        env=env,
        stdout=subprocess.DEVNULL,
    )
    data = json.loads(Path(out).read_text())
    os.unlink(out)
    return data


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("before")
    parser.add_argument("after")
    parser.add_argument("--rounds", type=int, default=3)
    args, bench_args = parser.parse_known_args(argv)
    bench_args = [a for a in bench_args if a != "--"]
    with tempfile.TemporaryDirectory() as tmp:
        trees = {
            "before": _checkout(args.before, Path(tmp) / "before"),
            "after": _checkout(args.after, Path(tmp) / "after"),
        }
        best: dict = {}
        try:
            for _ in range(args.rounds):
                for label, tree in trees.items():
                    for r in _run(tree, bench_args)["results"]:
                        key = (label, r["robot"])
                        old = best.get(key)
                        for path, us in r["us_per_state"].items():
                            if old is None or us < old["us"][path]:
                                best.setdefault(key, {"us": {}, "ratio": {}})
                                best[key]["us"][path] = us
                                best[key]["ratio"][path] = r["ratio_to_peer"].get(path, 1.0)
        finally:
            for tree in trees.values():
                if tree != ROOT:
                    subprocess.run(
                        ["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)],
                        capture_output=True,
                    )
    print(f"before = {args.before}, after = {args.after}, best of {args.rounds} rounds")
    print(f"{'robot':<11} {'path':<8} {'before us':>10} {'after us':>10} {'x peer before':>14} "
          f"{'x peer after':>13}")  # fmt: skip
    for robot in sorted({k[1] for k in best}):
        b, a = best[("before", robot)], best[("after", robot)]
        for path in ("batched", "single", "peer"):
            print(
                f"{robot:<11} {path:<8} {b['us'][path]:>10.1f} {a['us'][path]:>10.1f} "
                f"{b['ratio'].get(path, 1.0):>14.1f} {a['ratio'].get(path, 1.0):>13.1f}"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
