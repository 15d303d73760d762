"""Everything the paper computes, at one state (:func:`analyze`) or at N (:func:`analyze_batch`).

Both run :func:`._kernel.evaluate`; ``analyze`` is a stack of one (with the
polytope's vertices and the kinematic ellipsoid), ``analyze_batch`` chunks of
``chunk_size`` states (facets only).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._records import build, summary_repr
from .._validation import (
    MAX_CHUNK_SIZE,
    StateError,
    check_count,
    check_direction,
    check_joint_vector,
    check_states,
    check_torque_limits,
    check_vector,
)
from ..capability import AccelerationPolytope, empirical_beta
from ..dynamics import BatchTerms, DynamicsTerms
from ..ellipsoid import Ellipsoid
from ..robot import torque_limits
from ._kernel import KERNEL_STATES, Evaluation, evaluate, states_per_call
from ._results import BatchAnalysis, CapabilityAnalysis, DirectionalCapability

__all__ = [
    "DEFAULT_CHUNK_SIZE",
    "VelocitySweep",
    "analyze",
    "analyze_terms",
    "analyze_batch",
    "analyze_terms_batch",
    "iter_analyze_batch",
    "velocity_sweep",
]

DEFAULT_CHUNK_SIZE = 4096
"""States per chunk: large enough to amortize numpy's per-call cost, small
enough that a chunk of a 7-joint arm's work arrays stays in a few MB."""


def _as_terms(terms: DynamicsTerms | BatchTerms) -> BatchTerms:
    """Terms given by a user as a float64 stack (shapes are checked by the kernel)."""
    stack = terms.stack() if isinstance(terms, DynamicsTerms) else terms
    values = {}
    for name in ("q", "qd", "M", "C", "G", "J", "jdot_qdot", "x"):
        try:
            values[name] = np.asarray(getattr(stack, name), dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"{name} must be numeric, got {getattr(stack, name)!r}") from None
    return BatchTerms(**values)


def _single(result: Evaluation, terms: DynamicsTerms, robot: str, d) -> CapabilityAnalysis:
    """Row 0 of an evaluation as a :class:`CapabilityAnalysis`."""
    P = result.polytopes.item(0, AccelerationPolytope)
    axes, radii = result.ellipsoid_axes[0], result.ellipsoid_radii[0]
    x_vel = result.x_vel[0]
    directional = None
    if result.directional is not None:
        t = float(result.directional[0])
        directional = build(DirectionalCapability, direction=d, max=None if np.isnan(t) else t)
    margin = float(result.margin[0])
    return build(
        CapabilityAnalysis,
        robot=robot,
        terms=terms,
        x_vel=x_vel,
        x_grav=result.x_grav[0],
        x_bias=result.x_bias[0],
        polytope=P,
        ellipsoid=build(Ellipsoid, center=P.center, axes=axes, radii=radii),
        # centred like the polytope without the velocity bias: x_grav + J M^-1 (lo + hi) / 2
        ellipsoid_gravity_only=build(Ellipsoid, center=P.center - x_vel, axes=axes, radii=radii),
        radius=max(0.0, margin) + 0.0,  # = acceleration_radius(polytope); no -0.0
        margin=margin,
        directional=directional,
    )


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
    stack = _as_terms(terms)
    n, m = stack.M.shape[-1], stack.J.shape[-2] if stack.J.ndim == 3 else 0
    lo, hi = check_torque_limits(n, tau_min=tau_min, tau_max=tau_max)
    d = None if direction is None else check_direction("direction", direction, m)
    result = evaluate(stack, lo, hi, d)
    return _single(result, stack[0], robot, d)


def analyze(
    robot, q: ArrayLike, qd: ArrayLike | None = None, *, direction: ArrayLike | None = None
) -> CapabilityAnalysis:
    """Analyse the acceleration capability of ``robot`` at the state (q, qd).

    Parameters
    ----------
    robot : RobotModel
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
    q = check_joint_vector("q", q, robot)
    qd = np.zeros(robot.n) if qd is None else check_joint_vector("qd", qd, robot)
    d = None if direction is None else check_direction("direction", direction, robot.m)
    lo, hi = torque_limits(robot)
    terms = robot.batch_terms(q[None], qd[None], check_input=False)
    result = evaluate(terms, lo, hi, d)
    return _single(result, terms[0], robot.name, d)


def analyze_terms_batch(
    terms: BatchTerms,
    *,
    tau_min: ArrayLike,
    tau_max: ArrayLike,
    direction: ArrayLike | None = None,
    robot: str = "",
    facets: bool = True,
    polytopes: bool = False,
) -> BatchAnalysis:
    """The batched analysis from precomputed dynamics terms (plain arrays, one chunk).

    Parameters
    ----------
    terms : BatchTerms
        Stacked M, C, G, J, jdot_qdot and x.
    tau_min, tau_max : (n,) array_like
        Torque limits.
    direction : (m,) array_like, optional
    robot : str
        Name recorded in the result.
    facets : bool, default True
        Keep the packed facets.
    polytopes : bool, default False
        Keep the polytopes (a :class:`~dynmanip.zonotope.ZonotopeBatch`).
    """
    stack = _as_terms(terms)
    n = stack.M.shape[-1]
    m = stack.J.shape[-2] if stack.J.ndim == 3 else 0
    lo, hi = check_torque_limits(n, tau_min=tau_min, tau_max=tau_max)
    d = None if direction is None else check_direction("direction", direction, m)
    return _batch(stack, lo, hi, d, robot, facets, polytopes)


def _batch(
    terms: BatchTerms, lo, hi, d, robot: str, facets: bool, polytopes: bool = False
) -> BatchAnalysis:
    N = len(terms)
    if N > KERNEL_STATES:  # the kernel's work arrays stay in cache: about 10 % faster
        parts = []
        for start in range(0, N, KERNEL_STATES):
            try:
                part = _batch(terms[start : start + KERNEL_STATES], lo, hi, d, robot, facets,
                              polytopes)  # fmt: skip
            except StateError as exc:
                raise exc.shifted(start, N) from None
            parts.append(part)
        return BatchAnalysis.concatenate(parts)
    r = evaluate(terms, lo, hi, d)
    P = r.polytopes
    return build(
        BatchAnalysis,
        robot=robot,
        q=terms.q,
        qd=terms.qd,
        x=terms.x,
        x_vel=r.x_vel,
        x_grav=r.x_grav,
        x_bias=r.x_bias,
        center=P.center,
        radius=np.maximum(r.margin, 0.0) + 0.0,  # + 0.0: no -0.0 on the boundary
        margin=r.margin,
        direction=d,
        directional=r.directional,
        ellipsoid_radii=r.ellipsoid_radii,
        ellipsoid_axes=r.ellipsoid_axes,
        rank=P.rank,
        facet_count=P.facet_count,
        normals=P.normals if facets else None,
        offsets=P.offsets if facets else None,
        generic=P.generic,
        polytopes=P if polytopes else None,
    )


def iter_analyze_batch(
    robot,
    Q: ArrayLike,
    QD: ArrayLike | None = None,
    *,
    direction: ArrayLike | None = None,
    chunk_size: int = DEFAULT_CHUNK_SIZE,
    facets: bool = True,
    polytopes: bool = False,
) -> Iterator[tuple[int, BatchAnalysis]]:
    """Yield ``(start, result)`` for consecutive chunks of the states.

    ``result`` covers rows ``start : start + len(result)`` of ``Q``; only one
    chunk's arrays are alive at a time.

    Parameters
    ----------
    robot, Q, QD, direction, chunk_size, facets, polytopes
        As for :func:`analyze_batch`.

    Yields
    ------
    start : int
    result : BatchAnalysis
    """
    Q, QD = check_states(robot.n, Q, QD)
    chunk_size = check_count(
        "chunk_size", chunk_size, maximum=MAX_CHUNK_SIZE, why="larger chunks are no faster"
    )
    d = None if direction is None else check_direction("direction", direction, robot.m)
    lo, hi = torque_limits(robot)
    chunk_size = min(chunk_size, states_per_call(robot.m, robot.n))  # many joints: many facets
    for start in range(0, Q.shape[0], chunk_size):
        stop = min(start + chunk_size, Q.shape[0])
        terms = robot.batch_terms(Q[start:stop], QD[start:stop], check_input=False)
        try:
            part = _batch(terms, lo, hi, d, robot.name, facets, polytopes)
        except StateError as exc:  # name the state by its row of Q, not of the chunk
            raise exc.shifted(start, Q.shape[0]) from None
        yield start, part


def analyze_batch(
    robot,
    Q: ArrayLike,
    QD: ArrayLike | None = None,
    *,
    direction: ArrayLike | None = None,
    chunk_size: int = DEFAULT_CHUNK_SIZE,
    facets: bool = True,
    polytopes: bool = False,
    progress: Callable[[int], object] | None = None,
) -> BatchAnalysis:
    """The capability analysis of :func:`analyze` at N states.

    Parameters
    ----------
    robot : RobotModel
    Q : (N, n) array_like
        Joint positions, one state per row.
    QD : (N, n) array_like, optional
        Joint velocities; zero (at rest) by default.
    direction : (m,) array_like, optional
        Task-space direction for the directional capability.
    chunk_size : int, default 4096
        States per chunk; bounds the working memory.  Fewer when the
        polytopes have many facets (many joints): a chunk's facets stay
        within :data:`~dynmanip.analysis._kernel.FACET_BUDGET` values.
    facets : bool, default True
        Keep the packed facets (``normals``, ``offsets``); False saves
        ``N F (m + 1)`` floats when only the scalar measures are wanted.
    polytopes : bool, default False
        Keep the polytopes themselves (``result.polytopes``, a
        :class:`~dynmanip.zonotope.ZonotopeBatch`).
    progress : callable, optional
        Called with the number of states finished after each chunk (e.g.
        ``tqdm(...).update``).

    Returns
    -------
    BatchAnalysis

    Examples
    --------
    >>> from dynmanip.robot import chiacchio3
    >>> res = analyze_batch(chiacchio3(), [[1.5708, -1.5708, -1.5708]] * 2, [[1, 1, 1], [0, 0, 0]])
    >>> res.x_vel.round(3).tolist()
    [[1.072, 3.697], [0.0, 0.0]]
    """
    Q, QD = check_states(robot.n, Q, QD)
    parts = []
    for _, part in iter_analyze_batch(
        robot, Q, QD, direction=direction, chunk_size=chunk_size, facets=facets,
        polytopes=polytopes,
    ):  # fmt: skip
        parts.append(part)
        if progress is not None:
            progress(len(part))
    if not parts:  # N = 0
        d = None if direction is None else check_direction("direction", direction, robot.m)
        terms = robot.batch_terms(Q, QD)
        return _batch(terms, *torque_limits(robot), d, robot.name, facets, polytopes)
    return BatchAnalysis.concatenate(parts)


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

    def __repr__(self) -> str:
        speeds = f"{self.speed.min():.4g} .. {self.speed.max():.4g}" if self.speed.size else "none"
        return summary_repr(
            self, q=self.q, qd_direction=self.qd_direction, speeds=speeds, beta=self.beta
        )


def velocity_sweep(robot, q: ArrayLike, qd_direction: ArrayLike, omega: ArrayLike) -> VelocitySweep:
    """Analyse ``robot`` at ``q`` for qd = w * qd_direction, for each w in ``omega``.

    Parameters
    ----------
    robot : RobotModel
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
    q = check_vector("q", q, robot.n)
    direction = check_vector("qd_direction", qd_direction, robot.n)
    if not np.any(direction):
        raise ValueError("qd_direction must be a non-zero vector")
    omega = check_vector("omega", omega)
    if omega.size == 0:
        raise ValueError("omega must have at least one entry")
    qd = omega[:, None] * direction
    res = analyze_batch(robot, np.tile(q, (omega.size, 1)), qd, facets=False)
    moving = np.any(qd != 0, axis=1)
    beta = empirical_beta(res.x_vel[moving], qd[moving]) if moving.any() else float("nan")
    return VelocitySweep(
        q=q,
        qd_direction=direction,
        omega=omega,
        speed=np.abs(omega) * np.linalg.norm(direction),
        qd=qd,
        radius=res.radius,
        margin=res.margin,
        x_vel=res.x_vel,
        x_grav=res.x_grav,
        beta=beta,
    )
