"""The paper's set-ups and printed values, written once.

Rosenstein & Grupen, "Velocity-Dependent Dynamic Manipulability", Section III.
The arm itself (link lengths and masses, L = diag(100, 30, 4) N m) is
:func:`dynmanip.robot.chiacchio3`.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "CASE_A_Q",
    "CASE_A_QD_DIRECTION",
    "CASE_A_OMEGA_MAX",
    "CASE_A_PRINTED",
    "PRINTED_ROUNDING",
    "PAPER_BETA",
    "PAPER_BETA_ROUNDING",
    "CASE_B_DIRECTION",
    "CASE_B_DRIVE",
    "CASE_B_SPEED",
    "CASE_B_MOVING_Q",
    "CASE_C_PAYLOAD",
    "CASE_C_TIMES",
]

# ----------------------------------------------------------- A: increasing velocity
CASE_A_Q = np.array([np.pi / 2, -np.pi / 2, -np.pi / 2])
"""The configuration of Fig. 1 (and the start of case B): q = [pi/2, -pi/2, -pi/2] rad."""

CASE_A_QD_DIRECTION = np.ones(3)
"""The joint velocities of Figs. 1 and 2 are w [1, 1, 1]."""

CASE_A_OMEGA_MAX = 4.0
"""Fig. 2 sweeps w from 0 to 4 rad/s."""

CASE_A_PRINTED = {
    "M": np.array([[4.494, 0.711, -0.100], [0.711, 0.861, 0.050], [-0.100, 0.050, 0.050]]),
    "C": np.array([4.440, -0.680, -0.480]),
    "G": np.array([12.569, 12.570, 0.000]),
    "J": np.array([[-0.500, 0.500, 0.500], [0.800, 0.800, 0.000]]),
    "Jqd_label": np.array([-3.200, 3.500]),  # printed as "J qd"
    "x_vel": np.array([1.072, 3.697]),
    "x_grav": np.array([0.000, -12.400]),
}
"""The values printed in Section III-A for w = 1 (three decimals)."""

PRINTED_ROUNDING = 0.0005
"""Half a unit in the third decimal: the tolerance of the printed values."""

PAPER_BETA = 1.28
"""The empirical constant of Eq. (19) along qd ~ [1, 1, 1] (Section III-A)."""

PAPER_BETA_ROUNDING = 0.005
"""beta is printed with two decimals."""

# ------------------------------------------------------------ B: exploiting redundancy
CASE_B_DIRECTION = (-1.0, 0.0)
"""Leftward: the direction of the objective."""

CASE_B_DRIVE = 0
CASE_B_SPEED = 1.0
"""Joint 1 (index 0) drives the self-motion at 1 rad/s."""

CASE_B_MOVING_Q = (2.02, -2.34, 0.00)
"""The configuration the paper names for the moving optimum."""

# --------------------------------------------------------------- C: raising a payload
CASE_C_PAYLOAD = 6.5
"""kg at the tip."""

CASE_C_TIMES = {
    "all_at_limits": 0.05,
    "low_velocity": 0.40,
    "downward": 0.75,
    "kick": 0.92,
    "transfer": 1.5,
}
"""Times the paper gives for the features of the movement (Section III-C), in s."""
