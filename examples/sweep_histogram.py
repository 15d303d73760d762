"""How velocity eats into r* over the workspace: a sweep's histogram of r* at rest and moving.

Run ``python examples/sweep_histogram.py [OUT.png]``; writes ``sweep_histogram.png`` by default.
"""

import sys

import dynmanip as dm
from dynmanip.plotting import radius_histogram_figure
from dynmanip.sweep import sweep

out = sys.argv[1] if len(sys.argv) > 1 else "sweep_histogram.png"
result = sweep(dm.chiacchio3(), samples=20_000, seed=0, speed=3.0)
fig = radius_histogram_figure(result)
fig.savefig(out, dpi=120, bbox_inches="tight")
print(
    f"wrote {out}: global acceleration radius {result.global_radius_static:.2f} m/s^2 at rest, "
    f"{result.global_radius:.2f} moving"
)
