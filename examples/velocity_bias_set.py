"""The velocity-bias set: where joint velocity can move the acceleration polytope.

Run ``python examples/velocity_bias_set.py [OUT.png]``; writes ``velocity_bias_set.png`` by default.
"""

import sys

import matplotlib.pyplot as plt
import numpy as np

import dynmanip as dm
from dynmanip.plotting import plot_bias_set_panel, plot_velocity_manipulability
from dynmanip.velocity_map import velocity_analysis

out = sys.argv[1] if len(sys.argv) > 1 else "velocity_bias_set.png"
arm = dm.chiacchio3()
va = velocity_analysis(arm, [np.pi / 2, -np.pi / 2, -np.pi / 2])
speed = 4.0  # rad/s

fig, (a, b) = plt.subplots(1, 2, figsize=(11, 5.6), gridspec_kw={"width_ratios": [1.3, 1]})
plot_velocity_manipulability(va, speed, a)
a.set_title(f"what |qd| <= {speed:g} rad/s does to the polytope", fontsize=10)
plot_bias_set_panel(va, b)
b.set_title(f"velocity-bias set at |qd| <= 1: beta = {va.map.beta.beta:.3f}", fontsize=10)
for ax, unit in ((a, "m/s$^2$"), (b, "m/s$^2$ per (rad/s)$^2$")):
    ax.set_aspect("equal")
    ax.set_xlabel(f"x acceleration ({unit})")
    ax.set_ylabel(f"y acceleration ({unit})")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, fontsize=8.5)
fig.savefig(out, dpi=120, bbox_inches="tight")
print(f"wrote {out}")
