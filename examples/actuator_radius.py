"""r* along the paper's Figure 2 sweep with real motors: torque-speed lines and friction.

Run ``python examples/actuator_radius.py [OUT.png [OUT.csv]]``; writes
``actuator_radius.png`` by default, and the curves' data when a CSV path is given.

Case A's posture q = [pi/2, -pi/2, -pi/2], qd = w [1, 1, 1] for w in [0, 4] rad/s
(the paper's Figure 2), with the paper's ideal actuators and with a motor
torque-speed line of no-load speed 4 rad/s on every joint, without and with
friction (B = 0.1 N m s/rad, F = 0.2 N m on every joint).
"""

import sys

import matplotlib.pyplot as plt
import numpy as np
from scipy.optimize import brentq

import dynmanip as dm
from dynmanip.velocity_map import velocity_analysis

Q = np.array([np.pi / 2, -np.pi / 2, -np.pi / 2])
DIRECTION = np.ones(3)
OMEGA0, VISCOUS, COULOMB = 4.0, 0.1, 0.2

arm = dm.chiacchio3()
models = {  # CSV column suffix: (label, robot)
    "ideal": ("ideal actuators (the paper's Fig. 2)", arm),
    "motors": (f"motor lines, omega0 = {OMEGA0:g} rad/s", arm.with_actuators(no_load_speed=OMEGA0)),
    "motors_friction": (
        f"motor lines and friction (B = {VISCOUS:g}, F = {COULOMB:g})",
        arm.with_actuators(no_load_speed=OMEGA0, viscous=VISCOUS, coulomb=COULOMB),
    ),
}
omega = np.linspace(0.0, 4.0, 401)
speed = omega * np.linalg.norm(DIRECTION)


def zero_speed(robot) -> float:
    """The first |qd| along the sweep where r* reaches 0 (Brent root of the signed margin)."""
    margin = dm.velocity_sweep(robot, Q, DIRECTION, omega).margin
    i = int(np.flatnonzero(margin < 0)[0])
    w = brentq(
        lambda w: dm.analyze(robot, Q, w * DIRECTION).margin, omega[i - 1], omega[i], xtol=1e-12
    )
    return float(w * np.linalg.norm(DIRECTION))


fig, ax = plt.subplots(figsize=(8.5, 4.8))
columns = {"omega": omega, "speed": speed}
for (key, (label, robot)), style in zip(models.items(), ("-", "--", ":")):
    radius = dm.velocity_sweep(robot, Q, DIRECTION, omega).radius
    v0 = zero_speed(robot)
    (line,) = ax.plot(speed, radius, style, lw=2, label=f"{label}: r* = 0 at |qd| = {v0:.3f}")
    columns[f"radius_{key}"] = radius
    k = int(np.argmax(radius))
    print(
        f"{label}: r* reaches 0 at |qd| = {v0:.4f} rad/s (w = {v0 / np.sqrt(3):.4f}); "
        f"peak r* {radius[k]:.2f} m/s^2 at |qd| = {speed[k]:.3f}"
    )
# the a priori bound over every |qd| <= v (dynmanip velocity), ideal and with the real motors
va = velocity_analysis(models["motors_friction"][1], Q)
for key, rob, style in (
    ("ideal", va.robustness, "-"),
    ("motors_friction", va.robustness_actuators, ":"),
):
    columns[f"robust_radius_{key}"] = rob.radius(speed)
    ax.plot(speed, columns[f"robust_radius_{key}"], style, color="0.45", lw=1.2,
            label=f"bound over every |qd| <= v ({key.replace('_', ' + ')}): "
            f"safe speed {rob.safe_speed:.3f}, zero speed {rob.zero_speed:.3f}")  # fmt: skip
    print(f"robust bound, {key}: safe speed {rob.safe_speed:.4f}, zero speed {rob.zero_speed:.4f}")
ax.set_xlabel("joint speed |qd| (rad/s), qd = w [1, 1, 1]")
ax.set_ylabel("acceleration radius r* (m/s$^2$)")
ax.set_xlim(0, speed[-1])
ax.set_ylim(0, None)
ax.set_title("Case A's posture: what real motors do to the Figure 2 curve", fontsize=10)
ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), fontsize=8.5)
out = sys.argv[1] if len(sys.argv) > 1 else "actuator_radius.png"
fig.savefig(out, dpi=110, bbox_inches="tight")
print(f"wrote {out}")
if len(sys.argv) > 2:  # the figure's data, beside it
    from dynmanip.report import write_csv

    print(f"wrote {write_csv(sys.argv[2], columns)}")
