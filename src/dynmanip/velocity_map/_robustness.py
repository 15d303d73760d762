"""The velocity-robust acceleration radius r*(q, v) and the safe and zero speeds at q."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import (
    as_real_array,
    check_fraction,
    check_torque_limits,
    check_vector,
)
from ..capability import ACCELERATION_RANGE, AccelerationPolytope, acceleration_polytope
from ..dynamics import single_torque_to_acceleration
from ._actuated import actuated_speed, facet_rates
from ._hessians import check_hessians, combine

__all__ = [
    "VelocityRobustness",
    "check_qd_scale",
    "robust_polygon",
    "robustness_from_polytope",
    "velocity_robustness",
]


def check_qd_scale(qd_scale, n: int):
    """Per-joint velocity scale: None, or a positive finite (n,) vector."""
    if qd_scale is None:
        return None
    s = check_vector("qd_scale", qd_scale, n)
    if np.any(s <= 0):
        raise ValueError(f"qd_scale must be positive, got {s.tolist()}")
    return s


@dataclass(frozen=True)
class VelocityRobustness:
    """Velocity-robust acceleration radius, safe speed and zero speed at a configuration.

    With the stationary polytope ``P0 = {x : n_i . x <= d_i}`` (gravity
    bias only), the polytope at ``qd`` is ``P0 + x_vel(qd)``: same normals,
    offsets ``d_i + n_i . x_vel(qd)``.  Over ``|qd| <= v`` the worst offset of
    facet i is ``d_i + v^2 min(0, lambda_i)`` with ``lambda_i`` the smallest
    eigenvalue of ``N_i = sum_k n_ik H_k``, so

    .. math:: r^*(q, v) = \\max\\Big(0, \\min_i \\big[d_i + v^2 \\min(0, \\lambda_i)\\big]\\Big).

    Attributes
    ----------
    normals : (f, m) ndarray
        Unit facet normals of the polytope (independent of qd).
    offsets : (f,) ndarray
        Facet offsets d_i of the stationary polytope, m/s^2.
    facet_eigenvalues : (f,) ndarray
        lambda_i = lambda_min(N_i): the fastest rate (per (rad/s)^2) at which
        velocity can pull facet i towards zero acceleration (negative) --
        non-negative means no velocity moves it inwards.
    facet_qd : (f, n) ndarray
        Unit joint velocities attaining lambda_i (the worst direction per facet).
    stationary_radius : float
        r*(q, 0), the acceleration radius at rest, m/s^2.
    fraction : float
        Fraction of the stationary radius that the safe speed preserves.
    safe_speed : float
        Largest v with ``r*(q, v) >= fraction * r*(q, 0)``, rad/s (inf when
        no velocity reduces the radius; 0 when the stationary radius is 0).
    zero_speed : float
        Smallest v with ``r*(q, v) = 0`` (inf / 0 likewise).
    flat : bool
        True for a rank-deficient polytope (no interior, every radius 0).
    facet_rates, facet_coulomb : (f,) ndarray or None
        With real actuators (:mod:`._actuated`): the rate beta_i (m/s^2 per
        rad/s) at which motor lines and viscous friction can lower facet i's
        offset, and the most Coulomb friction can lower it (m/s^2).  None for
        ideal actuators, where every radius and speed is exact; with them the
        radii are certified lower bounds.
    empty_speed : float
        The speed from which some joint's torque box can be empty (inf for
        ideal actuators); every radius is 0 from there on.
    """

    normals: NDArray[np.float64]
    offsets: NDArray[np.float64]
    facet_eigenvalues: NDArray[np.float64]
    facet_qd: NDArray[np.float64]
    stationary_radius: float
    fraction: float
    safe_speed: float
    zero_speed: float
    flat: bool
    facet_rates: NDArray[np.float64] | None = None
    facet_coulomb: NDArray[np.float64] | None = None
    empty_speed: float = math.inf

    @property
    def actuated(self) -> bool:
        """True when real actuators (motor lines, friction) enter the radii."""
        return self.facet_rates is not None

    def _actuated_offsets(self, v, worst):
        """``worst`` (..., f) lowered by the actuators at speeds v: ``- v beta - c [v > 0]``."""
        if not self.actuated:
            return worst
        drop = np.multiply.outer(v, self.facet_rates)
        drop = drop + np.multiply.outer(v > 0, self.facet_coulomb)
        return np.where(np.asarray(v >= self.empty_speed)[..., None], -np.inf, worst - drop)

    def _speeds(self, speed) -> NDArray[np.float64]:
        v = as_real_array("speed", speed)
        if not np.all(np.isfinite(v)) or np.any(v < 0):
            raise ValueError(f"speed must be finite and non-negative, got {speed!r}")
        peak = float(np.max(np.abs(self.facet_eigenvalues), initial=0.0))
        fastest = float(np.max(v, initial=0.0))
        # v^2 |lambda| is the largest shift of a facet; refuse it beyond the geometry's range
        if peak and fastest > math.sqrt(ACCELERATION_RANGE / peak):
            raise ValueError(
                f"speed is too large: {fastest:g} rad/s shifts the polytope by "
                f"{fastest**2 * peak if fastest < 1e150 else math.inf:.3g} m/s^2 "
                f"(dynmanip computes accelerations up to {ACCELERATION_RANGE:.0e} m/s^2)"
            )
        return v

    def _shifts(self, v: NDArray[np.float64], eigenvalues: NDArray[np.float64]):
        """``v^2 lambda_i`` per speed and facet (zeros when every lambda_i is, whatever v)."""
        if not np.any(eigenvalues):
            return np.zeros(v.shape + eigenvalues.shape)
        return np.multiply.outer(v**2, eigenvalues)

    def radius(self, speed: ArrayLike) -> float | NDArray[np.float64]:
        """r*(q, v): the largest ball around 0 inside the polytope for every ``|qd| <= v``.

        ``speed`` may be a scalar (returns float) or an array (same shape).
        Non-increasing in v.
        """
        v = self._speeds(speed)
        if self.flat:
            out = np.zeros_like(v)
        else:
            worst = self.offsets + self._shifts(v, np.minimum(0.0, self.facet_eigenvalues))
            out = np.maximum(0.0, self._actuated_offsets(v, worst).min(axis=-1))
        return float(out) if out.ndim == 0 else out

    def radius_at_speed(self, speed: ArrayLike) -> float | NDArray[np.float64]:
        """The largest ball inside the polytope for every ``qd`` with ``|qd|`` exactly v.

        ``max(0, min_i [d_i + v^2 lambda_i])``, which equals
        ``min over |qd| = v of r*(q, qd)``; ``radius(v) = min(radius_at_speed(v),
        stationary_radius)``.  It can exceed the stationary radius when every
        velocity pushes the binding facet outwards.
        """
        v = self._speeds(speed)
        if self.flat:
            out = np.zeros_like(v)
        else:
            worst = self.offsets + self._shifts(v, self.facet_eigenvalues)
            out = np.maximum(0.0, self._actuated_offsets(v, worst).min(axis=-1))
        return float(out) if out.ndim == 0 else out

    def robust_offsets(self, speed: float) -> NDArray[np.float64]:
        """Offsets of the velocity-robust polytope ``∩_{|qd|<=v} (P0 + x_vel(qd))``, shape (f,).

        The intersection of all translates is exactly
        ``{x : n_i . x <= d_i + v^2 min(0, lambda_i)}``: the accelerations
        available whatever the joint velocity of norm at most v.
        """
        v = self._speeds(float(speed))
        worst = self.offsets + self._shifts(v, np.minimum(0.0, self.facet_eigenvalues))
        return self._actuated_offsets(v, worst)

    def worst_qd(self, speed: float) -> NDArray[np.float64]:
        """A joint velocity with ``|qd| <= v`` whose polytope has radius ``radius(v)``, (n,)."""
        v = float(self._speeds(speed))
        worst = self.robust_offsets(v)
        i = int(np.argmin(worst))
        if self.facet_eigenvalues[i] >= 0 or v == 0:
            return np.zeros(self.facet_qd.shape[1])
        return v * self.facet_qd[i]

    def safe_speed_for(self, fraction: float) -> float:
        """Largest v with ``r*(q, v) >= fraction * r*(q, 0)`` (closed form per facet).

        For facet i with ``lambda_i < 0`` the condition
        ``d_i + v^2 lambda_i >= c`` gives ``v <= sqrt((d_i - c) / -lambda_i)``;
        the safe speed is the smallest of these (inf if there is none).
        ``fraction = 0`` gives the zero speed.
        """
        fraction = float(fraction)
        if not (0.0 <= fraction <= 1.0):
            raise ValueError(f"fraction must lie in [0, 1], got {fraction!r}")
        return _speed_for(self, fraction)


def _speed_for(rob: VelocityRobustness, fraction: float) -> float:
    if rob.actuated:
        return actuated_speed(
            rob.offsets, rob.facet_eigenvalues, rob.facet_rates, rob.facet_coulomb,
            rob.empty_speed, rob.stationary_radius, rob.flat, fraction,
            _eig_tol(rob.facet_eigenvalues),
        )  # fmt: skip
    return _closed_form_speed(
        rob.offsets, rob.facet_eigenvalues, rob.stationary_radius, rob.flat, fraction
    )


def _closed_form_speed(offsets, lam, r0: float, flat: bool, fraction: float) -> float:
    """Largest v with min_i [d_i + v^2 min(0, lambda_i)] >= fraction * r0, per facet."""
    if flat or r0 <= 0.0:
        return 0.0
    inward = lam < -_eig_tol(lam)
    if not inward.any():
        return math.inf
    gaps = np.maximum(offsets[inward] - fraction * r0, 0.0)
    return float(np.sqrt(gaps / -lam[inward]).min())


def _eig_tol(lam: NDArray[np.float64]) -> float:
    return 1e-12 * max(1.0, float(np.abs(lam).max(initial=0.0)))


def velocity_robustness(
    J: ArrayLike,
    M: ArrayLike,
    H: ArrayLike,
    tau_limits: ArrayLike | None = None,
    *,
    tau_min: ArrayLike | None = None,
    tau_max: ArrayLike | None = None,
    x_grav: ArrayLike | None = None,
    fraction: float = 0.5,
) -> VelocityRobustness:
    """Velocity-robust acceleration radius r*(q, v), safe speed and zero speed.

    .. math:: r^*(q, v) = \\max\\Big(0, \\min_i \\big[d_i^0 + v^2
              \\min(0, \\lambda_{min}(\\textstyle\\sum_k n_{ik} H_k))\\big]\\Big)

    where ``n_i . x <= d_i^0`` are the facets of the stationary polytope
    (Eq. (12) with ``x_bias = x_grav``).  The formula is exact: the polytope
    at ``qd`` is the stationary one translated by ``x_vel(qd)``, a ball
    around 0 lies in it iff ``r <= d_i^0 + n_i . x_vel(qd)`` for every i,
    and ``min_{|qd| <= v} qd^T N_i qd = v^2 min(0, lambda_min(N_i))``.  The
    minimum over facets and the minimum over qd commute, so r*(q, v) is the
    minimum over ``|qd| <= v`` of the per-state r*, attained at
    :meth:`VelocityRobustness.worst_qd`.

    Parameters
    ----------
    J : (m, n) array_like
    M : (n, n) array_like
    H : (m, n, n) array_like
        Velocity Hessians at the same q (:func:`velocity_hessians`); scale
        them with :func:`scale_hessians` to measure speed against velocity limits.
    tau_limits : (n,) array_like, optional
        Symmetric torque limits.
    tau_min, tau_max : (n,) array_like, optional
        Asymmetric torque limits, keyword-only pair.
    x_grav : (m,) array_like, optional
        Gravity bias at q (Eq. (7)); zero by default.
    fraction : float, default 0.5
        For the safe speed, in (0, 1].

    Returns
    -------
    VelocityRobustness

    Examples
    --------
    Unit-square polytope, velocity pulling it along -x at rate 1:

    >>> rob = velocity_robustness(np.eye(2), np.eye(2), [[[-1.0, 0], [0, 0]], [[0, 0], [0, 0]]],
    ...                           [1.0, 1.0])
    >>> rob.stationary_radius, rob.radius(0.5), rob.safe_speed, rob.zero_speed
    (1.0, 0.75, 0.7071067811865476, 1.0)
    """
    JMinv = single_torque_to_acceleration(J, M, "velocity robustness")
    m, n = JMinv.shape
    H = check_hessians(H)
    if H.shape != (m, n, n):
        raise ValueError(f"H must have shape {(m, n, n)} to match J, got {H.shape}")
    lo, hi = check_torque_limits(n, tau_limits, tau_min=tau_min, tau_max=tau_max)
    fraction = check_fraction("fraction", fraction)
    xg = np.zeros(m) if x_grav is None else check_vector("x_grav", x_grav, m)
    P0 = acceleration_polytope(J, M, tau_min=lo, tau_max=hi, x_bias=xg)
    return robustness_from_polytope(P0, H, fraction)


def robustness_from_polytope(
    P0: AccelerationPolytope, H, fraction: float, actuated=None
) -> VelocityRobustness:
    """The :class:`VelocityRobustness` of the stationary polytope ``P0`` under Hessians ``H``.

    ``actuated``, optional: ``(actuators, tau_min, tau_max, qd_scale)`` of real
    actuators (:mod:`._actuated`); ignored when the actuators are ideal.
    """
    w, V = np.linalg.eigh(combine(H, P0.normals))
    lam = w[:, 0].copy()
    flat = bool(P0.is_flat)
    r0 = 0.0 if flat else max(0.0, float(P0.offsets.min()))
    rates = {}  # ideal actuators: the exact closed forms (no rates)
    if actuated is not None and not actuated[0].ideal:
        act, lo, hi, scale = actuated
        beta, coul, empty = facet_rates(P0.normals, P0.generators, act, lo, hi, scale)
        rates = {"facet_rates": beta, "facet_coulomb": coul, "empty_speed": empty}
    rob = VelocityRobustness(
        normals=P0.normals, offsets=P0.offsets, facet_eigenvalues=lam,
        facet_qd=V[:, :, 0].copy(), stationary_radius=r0, fraction=fraction,
        safe_speed=0.0, zero_speed=0.0, flat=flat, **rates,
    )  # fmt: skip
    return replace(rob, safe_speed=_speed_for(rob, fraction), zero_speed=_speed_for(rob, 0.0))


def _clip_halfplanes(normals, offsets, bound: float) -> NDArray[np.float64]:
    """Vertices (CCW) of ``{x : normals @ x <= offsets}`` in 2-D, clipped to a box."""
    poly = bound * np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    for nrm, off in zip(normals, offsets):
        if len(poly) == 0:
            break
        s = poly @ nrm - off
        new = []
        for k in range(len(poly)):
            a, b = poly[k], poly[(k + 1) % len(poly)]
            sa, sb = s[k], s[(k + 1) % len(poly)]
            if sa <= 0:
                new.append(a)
            if (sa < 0 < sb) or (sb < 0 < sa):
                new.append(a + (b - a) * (sa / (sa - sb)))
        poly = np.array(new).reshape(-1, 2)
    return poly


def robust_polygon(rob: VelocityRobustness, speed: float) -> NDArray[np.float64]:
    """Vertices (CCW) of the 2-D velocity-robust polytope at ``speed``; (0, 2) if empty."""
    if rob.normals.shape[1] != 2:
        raise ValueError("robust_polygon is for m = 2")
    off = rob.robust_offsets(speed)
    bound = 10.0 * max(1.0, float(np.abs(rob.offsets).max()))
    return _clip_halfplanes(rob.normals, off, bound)
