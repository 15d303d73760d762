"""Case A's acceleration polytope and ellipsoids, drawn on the arm (the paper's Fig. 1).

Run ``python examples/case_a_polytope.py [OUT.png]``; writes ``case_a_polytope.png`` by default.
"""

import sys

import numpy as np

import dynmanip as dm
from dynmanip.plotting import (
    new_axes,
    plot_arm,
    plot_ellipsoid,
    plot_point,
    plot_polytope,
)

out = sys.argv[1] if len(sys.argv) > 1 else "case_a_polytope.png"
arm = dm.chiacchio3()
q, qd = [np.pi / 2, -np.pi / 2, -np.pi / 2], [1.0, 1.0, 1.0]
res = dm.analyze(arm, q, qd)
x, s = res.terms.x, 0.02  # draw accelerations at the end-effector, 0.02 m per m/s^2

ax = new_axes(2, labels=("x (m)", "y (m)"))
at_tip = {"origin": x, "scale": s}
plot_polytope(res.polytope, ax, **at_tip, label="polytope (gravity + velocity)")
plot_ellipsoid(
    res.ellipsoid_gravity_only, ax, **at_tip, facecolor="0.45", label="ellipsoid, gravity only"
)
plot_ellipsoid(res.ellipsoid, ax, **at_tip, label="ellipsoid, gravity + velocity", zorder=3)
plot_arm(arm.link_points(q), ax, zorder=8)
plot_point(x, ax, label="end-effector = zero acceleration", zorder=9)
plot_point(x + s * res.polytope.centroid, ax, facecolor="white", label="polytope centroid")
ax.set_title(f"chiacchio3, q = [pi/2, -pi/2, -pi/2], qd = [1, 1, 1]: r* = {res.radius:.1f} m/s$^2$")
ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, fontsize=9)
ax.figure.set_size_inches(7.5, 6.5)
ax.figure.savefig(out, dpi=120, bbox_inches="tight")
print(f"wrote {out}")
