"""The Franka Panda's acceleration polytope in 3-D, with its ellipsoid visible inside.

Needs the ``[robots]`` extra (example-robot-data).  Run
``python examples/panda_polytope_3d.py [OUT.png]``; writes ``panda_polytope_3d.png`` by default.
"""

import sys

import numpy as np

import dynmanip as dm
from dynmanip.plotting import new_axes, plot_ellipsoid, plot_point, plot_polytope, plot_vector

out = sys.argv[1] if len(sys.argv) > 1 else "panda_polytope_3d.png"
panda = dm.load_robot("panda")
q = [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8]
qd = [2.0, -2.0, 1.0, 2.0, 0.0, 1.0, 0.0]
res = dm.analyze(panda, q, qd)

ax = new_axes(3, labels=[f"{c} acceleration (m/s$^2$)" for c in "xyz"])
plot_polytope(res.polytope, ax, label="acceleration polytope (translucent)")
plot_ellipsoid(res.ellipsoid, ax, label="weighted ellipsoid")
plot_point(np.zeros(3), ax, label="zero acceleration")
for name, vec, color in (("x_grav", res.x_grav, "C0"), ("x_vel", res.x_vel, "k")):
    plot_vector(
        np.zeros(3), vec, ax, color=color, label=f"{name} ({np.linalg.norm(vec):.1f} m/s$^2$)"
    )
ax.set_box_aspect((4, 4, 3), zoom=1.2)  # the z axis is stretched: this polytope is flat in z
ax.view_init(elev=28, azim=-55)
ax.set_title(f"Panda, qd = {qd} rad/s: r* = {res.radius:.1f} m/s$^2$ (z stretched)", fontsize=10)
ax.legend(loc="upper left", fontsize=9)
ax.figure.set_size_inches(7.2, 5.6)
ax.figure.savefig(out, dpi=100, bbox_inches="tight")
print(f"wrote {out}")
