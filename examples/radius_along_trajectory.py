"""r*, |x_vel| and |x_grav| along a Panda trajectory (the paper's Fig. 6a for any arm).

Run ``python examples/radius_along_trajectory.py [OUT.png]``; writes
``radius_along_trajectory.png`` by default.  Needs the ``[robots]`` extra.
"""

import sys

import numpy as np

import dynmanip as dm
from dynmanip.plotting import capability_vs_time_figure

out = sys.argv[1] if len(sys.argv) > 1 else "radius_along_trajectory.png"
panda = dm.load_robot("panda")
t = np.linspace(0.0, 4.0, 401)
q0 = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8])
amp = np.array([1.2, 0.5, 0.8, 0.6, 1.0, 0.6, 1.0])
w = 2 * np.pi / 4.0  # one period in 4 s
Q = q0 + amp * np.sin(w * t)[:, None]  # every joint swings through its range and back
QD = amp * w * np.cos(w * t)[:, None]
res = dm.analyze_batch(panda, Q, QD)

slowest = int(np.argmin(res.radius))
fig = capability_vs_time_figure(t, res, instants=[slowest], title=(
    f"Panda swinging sinusoidally: r* is smallest ({res.radius[slowest]:.1f} m/s$^2$) "
    f"at t = {t[slowest]:.2f} s (dotted)"
))  # fmt: skip
fig.savefig(out, dpi=120, bbox_inches="tight")
print(f"wrote {out}")
