"""One call for everything the paper computes at a state: :func:`analyze`."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _linalg
from ._validation import (
    check_direction,
    check_matrix,
    check_square,
    check_torque_limits,
    check_vector,
)
from .capability import AccelerationPolytope, directional_capability, signed_margin
from .dynamics import (
    DynamicsTerms,
    _check_positive_definite,
    _check_symmetric,
    _jminv,
    dynamics_terms,
)
from .ellipsoid import Ellipsoid
from .zonotope import RANK_RTOL, _zonotope

__all__ = [
    "CapabilityAnalysis",
    "DirectionalCapability",
    "VelocitySweep",
    "analyze",
    "analyze_terms",
    "velocity_sweep",
]


@dataclass(frozen=True)
class DirectionalCapability:
    """Largest acceleration along a unit direction.

    Attributes
    ----------
    direction : (m,) ndarray
        Unit direction.
    max : float or None
        Largest t with ``t * direction`` in the polytope (m/s^2); ``None``
        when the line misses the polytope.
    """

    direction: NDArray[np.float64]
    max: float | None


@dataclass(frozen=True)
class CapabilityAnalysis:
    """Acceleration capability of an arm at one state (q, qd).

    Attributes
    ----------
    robot : str
        Robot name.
    terms : DynamicsTerms
        M, C, G, J, jdot_qdot and x at the state.
    x_vel, x_grav, x_bias : (m,) ndarray
        Biases of Eqs. (6), (7) and (12), in m/s^2.
    polytope : AccelerationPolytope
        Acceleration polytope corrected for gravity and velocity.
    ellipsoid : Ellipsoid
        Weighted dynamic manipulability ellipsoid centred on ``x_bias``.
    ellipsoid_gravity_only : Ellipsoid
        The same ellipsoid centred on ``x_grav`` (the robot at rest).
    kinematic_ellipsoid : Ellipsoid
        ``{J qd : |qd| <= 1}``.
    radius : float
        Acceleration radius r* at this state.
    margin : float
        Signed distance from zero acceleration to the polytope boundary.
    directional : DirectionalCapability or None
        Present when a direction was asked for.
    """

    robot: str
    terms: DynamicsTerms
    x_vel: NDArray[np.float64]
    x_grav: NDArray[np.float64]
    x_bias: NDArray[np.float64]
    polytope: AccelerationPolytope
    ellipsoid: Ellipsoid
    ellipsoid_gravity_only: Ellipsoid
    kinematic_ellipsoid: Ellipsoid
    radius: float
    margin: float
    directional: DirectionalCapability | None = None

    def to_dict(self) -> dict:
        """The JSON form printed by ``dynmanip analyze --json`` (nested lists, SI units)."""
        t = self.terms

        def ell(e: Ellipsoid) -> dict:
            return {"center": e.center.tolist(), "axes": e.axes.tolist(), "radii": e.radii.tolist()}

        out = {
            "robot": self.robot,
            "q": t.q.tolist(),
            "qd": t.qd.tolist(),
            "M": t.M.tolist(),
            "C": t.C.tolist(),
            "G": t.G.tolist(),
            "J": t.J.tolist(),
            "jdot_qdot": t.jdot_qdot.tolist(),
            "x_vel": self.x_vel.tolist(),
            "x_grav": self.x_grav.tolist(),
            "x_bias": self.x_bias.tolist(),
            "polytope": {
                "vertices": self.polytope.vertices.tolist(),
                "normals": self.polytope.normals.tolist(),
                "offsets": self.polytope.offsets.tolist(),
                "centroid": self.polytope.centroid.tolist(),
            },
            "ellipsoid": ell(self.ellipsoid),
            "ellipsoid_gravity_only": ell(self.ellipsoid_gravity_only),
            "radius": self.radius,
            "margin": self.margin,
        }
        if self.directional is not None:
            out["directional"] = {
                "direction": self.directional.direction.tolist(),
                "max": self.directional.max,
            }
        return out


def analyze_terms(
    terms: DynamicsTerms,
    *,
    tau_min: ArrayLike,
    tau_max: ArrayLike,
    direction: ArrayLike | None = None,
    robot: str = "",
) -> CapabilityAnalysis:
    """The capability analysis from precomputed dynamics terms (plain arrays).

    Parameters
    ----------
    terms : DynamicsTerms
    tau_min, tau_max : (n,) array_like
        Torque limits.
    direction : (m,) array_like, optional
        Direction for the directional capability.
    robot : str
        Name recorded in the result.
    """
    # the checks of torque_to_acceleration, then those of the bias functions
    M = check_square("M", terms.M)
    J = check_matrix("J", terms.J, (None, M.shape[0]))
    _check_symmetric(M)
    _check_positive_definite(M)
    m, n = J.shape
    lo, hi = check_torque_limits(n, tau_min=tau_min, tau_max=tau_max)
    C = check_vector("C", terms.C, n)
    G = check_vector("G", terms.G, n)
    jdot_qdot = check_vector("jdot_qdot", terms.jdot_qdot, m)
    return _analysis(terms, J, M, C, G, jdot_qdot, lo, hi, direction, robot)


def _analysis(terms, J, M, C, G, jdot_qdot, lo, hi, direction, robot) -> CapabilityAnalysis:
    """:func:`analyze_terms` on validated arrays (M checked symmetric positive definite)."""
    # The same arithmetic as velocity_bias, gravity_bias, acceleration_polytope,
    # dynamic_manipulability_ellipsoid, kinematic_ellipsoid and signed_margin,
    # with J M^-1 solved once (not five times), one SVD call for both J M^-1 L
    # (the polytope's rank and both dynamic ellipsoids, which differ only in
    # their centres) and J (the kinematic ellipsoid), and the column norms of
    # J M^-1 L shared by the zonotope and the margin's tolerance.
    JMinv = _jminv(J, M)
    m, n = JMinv.shape
    x_vel = -JMinv @ C + jdot_qdot
    x_grav = -JMinv @ G
    x_bias = x_vel + x_grav
    offset = JMinv @ (0.5 * (lo + hi))
    maps = np.empty((2, n, m)).transpose(0, 2, 1)  # Fortran-ordered maps, like JMinv
    gens = np.multiply(JMinv, 0.5 * (hi - lo), out=maps[0])
    maps[1] = J
    U, s, _ = _linalg.svd(maps)
    norms = np.sqrt((gens * gens).sum(axis=0))  # = _column_norms(gens)
    polytope = _zonotope(
        gens, x_bias + offset, svd=(U[0], s[0], None), norms=norms, cls=AccelerationPolytope
    )
    axes, radii = _principal_axes(U, s)
    ellipsoid = Ellipsoid(center=x_bias + offset, axes=axes[0], radii=radii[0])
    directional = None
    if direction is not None:
        d = check_direction("direction", direction, m)
        directional = DirectionalCapability(d, directional_capability(polytope, d))
    margin = None
    if polytope.rank == m:  # signed_margin(polytope) when zero acceleration is inside
        slack = float(polytope.offsets.min())
        scale = float(norms.max()) if norms.size else 0.0
        if slack > RANK_RTOL * max(1.0, scale, float(np.abs(polytope.center).max())):
            margin = slack
    if margin is None:
        margin = signed_margin(polytope)  # outside or flat: the distance, by least squares
    return CapabilityAnalysis(
        robot=robot,
        terms=terms,
        x_vel=x_vel,
        x_grav=x_grav,
        x_bias=x_bias,
        polytope=polytope,
        ellipsoid=ellipsoid,
        ellipsoid_gravity_only=Ellipsoid(center=x_grav + offset, axes=axes[0], radii=radii[0]),
        kinematic_ellipsoid=Ellipsoid(center=np.zeros(m), axes=axes[1], radii=radii[1]),
        radius=max(0.0, margin),  # = acceleration_radius(polytope)
        margin=margin,
        directional=directional,
    )


def analyze(
    robot, q: ArrayLike, qd: ArrayLike | None = None, *, direction: ArrayLike | None = None
) -> CapabilityAnalysis:
    """Analyse the acceleration capability of ``robot`` at the state (q, qd).

    Parameters
    ----------
    robot : Robot
    q : (n,) array_like
        Joint positions.
    qd : (n,) array_like, optional
        Joint velocities; zero (the robot at rest) by default.
    direction : (m,) array_like, optional
        Direction for :func:`~dynmanip.capability.directional_capability`.

    Returns
    -------
    CapabilityAnalysis

    Examples
    --------
    >>> from dynmanip.robot import chiacchio3
    >>> a = analyze(chiacchio3(), [1.5708, -1.5708, -1.5708], [1, 1, 1])
    >>> a.x_vel.round(3).tolist()
    [1.072, 3.697]
    """
    if qd is None:
        qd = np.zeros(robot.n)
    terms = dynamics_terms(robot, q, qd)
    lo, hi = robot.tau_min, robot.tau_max
    if not hasattr(robot, "_state_terms"):  # any object with the Robot methods
        return analyze_terms(terms, tau_min=lo, tau_max=hi, direction=direction, robot=robot.name)
    # A Robot: dynamics_terms checked q, qd and the velocity terms, and M is
    # symmetric by construction; what is left of analyze_terms' checks is
    # done cheaply, and where a cheap test fails analyze_terms runs them all
    # (so the errors are the same).
    M, J, G = terms.M, terms.J, terms.G
    n = M.shape[0]
    finite = np.isfinite(M).all() and np.isfinite(J).all() and np.isfinite(G).all()
    if not (finite and _fine(lo, hi, n)):
        return analyze_terms(terms, tau_min=lo, tau_max=hi, direction=direction, robot=robot.name)
    _check_positive_definite(M)
    return _analysis(terms, J, M, terms.C, G, terms.jdot_qdot, lo, hi, direction, robot.name)


def _fine(lo, hi, n: int) -> bool:
    """Whether ``check_torque_limits(n, tau_min=lo, tau_max=hi)`` would accept ``lo, hi``
    as they are (finite float64 (n,) arrays with hi > lo); False when unsure."""
    if not (
        type(lo) is np.ndarray
        and type(hi) is np.ndarray
        and lo.dtype == np.float64
        and hi.dtype == np.float64
        and lo.shape == (n,)
        and hi.shape == (n,)
    ):
        return False
    lows, highs = lo.tolist(), hi.tolist()  # Python floats: no numpy warnings on inf or nan
    finite = math.isfinite(sum(lows) + sum(highs))  # (or an overflow: then unsure)
    return n > 0 and finite and all(map(float.__lt__, lows, highs))


def _principal_axes(U, s):
    """Axes and radii of :func:`~dynmanip.ellipsoid._ellipsoid_from_svd` for a stack of SVDs.

    ``U`` (N, m, m) and ``s`` (N, p) as from ``np.linalg.svd`` of an (N, m, n)
    stack; returns axes (N, m, m) (one unit axis per row, largest-magnitude
    component positive) and radii (N, m) (zero-padded when p < m).
    """
    N, m = U.shape[0], U.shape[1]
    axes = U.transpose(0, 2, 1).copy()
    rows = axes.reshape(N * m, m)
    lead = np.abs(rows).argmax(axis=1)
    rows *= np.sign(rows.ravel().take(lead + _row_starts(N * m, m)))[:, None]
    radii = np.zeros((N, m))
    radii[:, : s.shape[1]] = s
    return axes, radii


@functools.lru_cache(maxsize=16)
def _row_starts(rows: int, width: int):
    starts = np.arange(rows) * width
    starts.setflags(write=False)
    return starts


@dataclass(frozen=True)
class VelocitySweep:
    """Capability along a ray of joint velocities qd = w * qd_direction (Figure 2).

    Attributes
    ----------
    q : (n,) ndarray
        The fixed configuration.
    qd_direction : (n,) ndarray
        The velocity direction as given (not normalized).
    omega : (k,) ndarray
        Scale factors w.
    speed : (k,) ndarray
        |qd| = |w| |qd_direction| in rad/s.
    qd : (k, n) ndarray
    radius, margin : (k,) ndarray
        r* and the signed margin, m/s^2.
    x_vel, x_grav : (k, m) ndarray
    beta : float
        Empirical beta of Eq. (19): max |x_vel| / |qd|^2 over the sweep.
    """

    q: NDArray[np.float64]
    qd_direction: NDArray[np.float64]
    omega: NDArray[np.float64]
    speed: NDArray[np.float64]
    qd: NDArray[np.float64]
    radius: NDArray[np.float64]
    margin: NDArray[np.float64]
    x_vel: NDArray[np.float64]
    x_grav: NDArray[np.float64]
    beta: float


def velocity_sweep(robot, q: ArrayLike, qd_direction: ArrayLike, omega: ArrayLike) -> VelocitySweep:
    """Analyse ``robot`` at ``q`` for qd = w * qd_direction, for each w in ``omega``.

    Parameters
    ----------
    robot : Robot
    q : (n,) array_like
    qd_direction : (n,) array_like
        Non-zero joint-velocity direction (the paper: [1, 1, 1]).
    omega : (k,) array_like
        Scale factors (the paper: 0 to 4 rad/s).

    Returns
    -------
    VelocitySweep

    Examples
    --------
    >>> from dynmanip.robot import chiacchio3
    >>> s = velocity_sweep(chiacchio3(), [1.5708, -1.5708, -1.5708], [1, 1, 1], [0, 1, 2])
    >>> round(s.beta, 2)
    1.28
    """
    from ._validation import check_vector
    from .capability import empirical_beta

    q = check_vector("q", q, robot.n)
    direction = check_vector("qd_direction", qd_direction, robot.n)
    if not np.any(direction):
        raise ValueError("qd_direction must be a non-zero vector")
    omega = check_vector("omega", omega)
    if omega.size == 0:
        raise ValueError("omega must have at least one entry")
    qd = omega[:, None] * direction
    results = [analyze(robot, q, v) for v in qd]
    moving = np.any(qd != 0, axis=1)
    x_vel = np.array([r.x_vel for r in results])
    beta = empirical_beta(x_vel[moving], qd[moving]) if moving.any() else float("nan")
    return VelocitySweep(
        q=q,
        qd_direction=direction,
        omega=omega,
        speed=np.abs(omega) * np.linalg.norm(direction),
        qd=qd,
        radius=np.array([r.radius for r in results]),
        margin=np.array([r.margin for r in results]),
        x_vel=x_vel,
        x_grav=np.array([r.x_grav for r in results]),
        beta=beta,
    )
