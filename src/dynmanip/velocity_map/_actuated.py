"""The velocity-robust radius with real actuators: motor lines shrink the box, friction moves it.

With ideal actuators the polytope at ``qd`` is the stationary one translated
by ``x_vel(qd)`` (:mod:`._robustness`).  With an
:class:`~dynmanip.actuators.ActuatorModel` two more things happen as the
joints move (while every box is non-empty):

* joint j's torque box shrinks and its middle moves, both linearly in
  ``|qd_j|`` along the motor line (``tau_max min(1, 1 - qd/omega0)`` and
  ``tau_min min(1, 1 + qd/omega0)``);
* friction ``B qd + F sign(qd)`` moves the centre by ``-J M^-1 tau_f``.

The facet normals stay those of the stationary polytope (a generator's
length changes, not its direction), and facet i's offset becomes

.. math:: d_i(\\dot q) = d_i^0 + \\dot q^T N_i \\dot q + \\sum_j \\ell_{ij}(\\dot q_j),

with ``l_ij`` linear in ``qd_j`` on each side of 0 (plus the Coulomb step).
With ``p_ij = n_i . (J M^-1)_j``, the rate at which ``l_ij`` lowers the
offset per unit ``|qd_j|`` is

* moving forwards: ``(p_ij + |p_ij|) tau_max_j / (2 omega0_j) + p_ij B_j``,
* moving backwards: ``(|p_ij| - p_ij) |tau_min_j| / (2 omega0_j) - p_ij B_j``,

and the Coulomb step lowers it by at most ``c_i = sum_j |p_ij| F_j``.  With
``delta_ij`` the larger of the two rates (or 0) and ``beta_i = |delta_i|``,
for every ``|qd| <= v``

.. math:: d_i(\\dot q) \\ge d_i^0 + v^2 \\min(0, \\lambda_i) - v \\beta_i - c_i [v > 0],

each term's own minimum over the ball.  So the robust radius with actuators
is a certified lower bound (exact without actuators, where beta = c = 0); it
is 0 from the **empty speed** on, the smallest ``|qd_j|`` at which a joint's
box is empty, and the safe and zero speeds follow per facet in closed form.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..actuators import ActuatorModel

__all__ = ["actuated_speed", "facet_rates"]


def facet_rates(
    normals: NDArray[np.float64],
    generators: NDArray[np.float64],
    act: ActuatorModel,
    tau_min: NDArray[np.float64],
    tau_max: NDArray[np.float64],
    qd_scale: NDArray[np.float64] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    """Per-facet decline rate beta_i, Coulomb drop c_i and the empty speed (see the module).

    Parameters
    ----------
    normals : (f, m) ndarray
        Unit facet normals of the stationary polytope.
    generators : (m, n) ndarray
        Its generators ``J M^-1 L`` (L the half-ranges of the peak limits).
    act : ActuatorModel
    tau_min, tau_max : (n,) ndarray
        Peak limits.
    qd_scale : (n,) ndarray, optional
        Speeds measured as ``|qd / qd_scale|``.

    Returns
    -------
    beta : (f,) ndarray
        m/s^2 per rad/s (per unit of the scaled speed).
    coulomb : (f,) ndarray
        m/s^2.
    empty_speed : float
        Smallest speed at which some joint's box can be empty (inf without motor lines).
    """
    half = 0.5 * tau_max - 0.5 * tau_min
    p = (normals @ generators) / half  # n_i . (J M^-1)_j
    w0 = act.no_load_speed
    with np.errstate(divide="ignore", invalid="ignore"):
        up = np.where(np.isfinite(w0), tau_max / (2.0 * w0), 0.0)
        down = np.where(np.isfinite(w0), -tau_min / (2.0 * w0), 0.0)
    B, F = act.viscous, act.coulomb
    forward = (p + np.abs(p)) * up + p * B
    backward = (np.abs(p) - p) * down - p * B
    delta = np.maximum(0.0, np.maximum(forward, backward))
    empty = act.empty_speed(tau_min, tau_max)
    if qd_scale is not None:
        delta = delta * qd_scale
        empty = empty / qd_scale
    return (
        np.linalg.norm(delta, axis=1),
        np.abs(p) @ F,
        float(np.min(empty, initial=math.inf)),
    )


def actuated_speed(
    offsets: NDArray[np.float64],
    lam: NDArray[np.float64],
    beta: NDArray[np.float64],
    coulomb: NDArray[np.float64],
    empty_speed: float,
    r0: float,
    flat: bool,
    fraction: float,
    tol: float,
) -> float:
    """Largest v with ``min_i [d_i - c_i - beta_i v + min(0, lambda_i) v^2] >= fraction r0``.

    Capped at the empty speed; 0 for a flat polytope or a zero stationary
    radius.  Per facet, with ``A = -min(0, lambda_i)`` and ``g = d_i - c_i -
    fraction r0 >= 0``, the positive root of ``A v^2 + beta v = g`` is
    ``2 g / (beta + sqrt(beta^2 + 4 A g))``.
    """
    if flat or r0 <= 0.0:
        return 0.0
    A = np.where(lam < -tol, -lam, 0.0)
    g = offsets - coulomb - fraction * r0
    if np.any(g < 0.0):
        return 0.0
    moving = (A > 0) | (beta > 0)
    if not moving.any():
        return float(empty_speed)
    a, b, c = A[moving], beta[moving], g[moving]
    with np.errstate(invalid="ignore", divide="ignore"):
        v = np.where(c > 0.0, 2.0 * c / (b + np.sqrt(b * b + 4.0 * a * c)), 0.0)
    return float(min(v.min(), empty_speed))
