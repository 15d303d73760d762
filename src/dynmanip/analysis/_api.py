"""Everything the paper computes, at one state (:func:`analyze`) or at N (:func:`analyze_batch`).

Both run :func:`._kernel.evaluate`; ``analyze`` is a stack of one (with the
polytope's vertices and the kinematic ellipsoid), ``analyze_batch`` chunks of
``chunk_size`` states (facets only).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._records import build
from .._validation import (
    MAX_CHUNK_SIZE,
    StateError,
    check_count,
    check_direction,
    check_joint_vector,
    check_states,
    check_torque_limits,
)
from ..actuators import ActuatorModel
from ..capability import AccelerationPolytope
from ..dynamics import BatchTerms, DynamicsTerms
from ..ellipsoid import Ellipsoid
from ..robot import (
    RadiusUnits,
    Robot,
    actuators_of,
    check_task_scale,
    radius_units,
    torque_limits,
)
from ._kernel import KERNEL_STATES, Evaluation, evaluate, states_per_call
from ._results import BatchAnalysis, CapabilityAnalysis, DirectionalCapability

__all__ = [
    "DEFAULT_CHUNK_SIZE",
    "analyze",
    "analyze_terms",
    "analyze_batch",
    "analyze_terms_batch",
    "iter_analyze_batch",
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


class _Actuation(NamedTuple):
    """The actuators at N states: effective limits, friction torque, speed-limit flags."""

    tau_min: NDArray[np.float64]  # (n,) when the same at every state, else (N, n)
    tau_max: NDArray[np.float64]
    tau_friction: NDArray[np.float64] | None  # (N, n); None without friction
    over_speed: NDArray[np.bool_]  # (N, n)


def _actuation(act: ActuatorModel | None, qd: NDArray[np.float64], lo, hi) -> _Actuation:
    """The torque box and friction of the actuators ``act`` at the velocities ``qd (N, n)``.

    Ideal actuators give the peak limits themselves, (n,), so that the kernel
    runs exactly as without an actuator model.
    """
    if act is None:
        return _Actuation(lo, hi, None, np.zeros(qd.shape, dtype=bool))
    over = act.over_speed(qd)
    if act.has_motor_lines:
        lo, hi = act.limits(qd, lo, hi)
    return _Actuation(lo, hi, act.friction(qd) if act.has_friction else None, over)


_EUCLIDEAN = RadiusUnits(None, None)


def _evaluate(
    terms: BatchTerms,
    lo,
    hi,
    d,
    act: ActuatorModel | None,
    units: RadiusUnits = _EUCLIDEAN,
    own_terms: bool = False,
):
    a = _actuation(act, terms.qd, lo, hi)
    result = evaluate(
        terms,
        a.tau_min,
        a.tau_max,
        d,
        tau_friction=a.tau_friction,
        task_scale=units.scale,
        radius=units.undefined is None,
        own_terms=own_terms,
    )
    return result, a


def _user_terms(terms, tau_min, tau_max, direction, actuators, task_scale):
    """The analysis inputs a user gave as arrays, checked: ``(stack, lo, hi, d, act, units)``."""
    stack = _as_terms(terms)
    n = stack.M.shape[-1]
    m = stack.J.shape[-2] if stack.J.ndim == 3 else 0
    lo, hi = check_torque_limits(n, tau_min=tau_min, tau_max=tau_max)
    d = None if direction is None else check_direction("direction", direction, m)
    units = RadiusUnits(check_task_scale(task_scale, m), None)
    return stack, lo, hi, d, _check_actuators(actuators, n), units


def _check_actuators(actuators, n: int) -> ActuatorModel | None:
    if actuators is None:
        return None
    if not isinstance(actuators, ActuatorModel) or actuators.n != n:
        raise ValueError(f"actuators must be an ActuatorModel of {n} joints, got {actuators!r}")
    return actuators


def _single(
    result: Evaluation,
    terms: DynamicsTerms,
    robot: str,
    d,
    a: _Actuation,
    units: RadiusUnits = _EUCLIDEAN,
    task_axes: tuple[str, ...] = (),
) -> CapabilityAnalysis:
    """Row 0 of an evaluation as a :class:`CapabilityAnalysis`."""
    over = a.over_speed[0]
    over_speed = bool(over.any())
    P = result.polytopes.item(0, AccelerationPolytope)
    axes, radii = result.ellipsoid_axes[0], result.ellipsoid_radii[0]
    x_vel = result.x_vel[0]
    directional = None
    if result.directional is not None:
        t = float(result.directional[0])
        directional = build(DirectionalCapability, direction=d, max=None if math.isnan(t) else t)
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
        # = acceleration_radius(polytope); + 0.0: no -0.0; NaN (undefined) stays NaN
        radius=margin if math.isnan(margin) else max(0.0, margin) + 0.0,
        margin=margin,
        directional=directional,
        task_axes=tuple(task_axes),
        task_scale=units.scale,
        radius_undefined=units.undefined,
        tau_min=(a.tau_min if a.tau_min.ndim == 1 else a.tau_min[0]).copy(),
        tau_max=(a.tau_max if a.tau_max.ndim == 1 else a.tau_max[0]).copy(),
        x_fric=result.x_fric[0],
        qd_within_limits=not over_speed,
        over_speed_joints=tuple(int(j) for j in np.flatnonzero(over)) if over_speed else (),
    )


def analyze_terms(
    terms: DynamicsTerms,
    *,
    tau_min: ArrayLike,
    tau_max: ArrayLike,
    direction: ArrayLike | None = None,
    robot: str = "",
    task_scale: ArrayLike | None = None,
    task_axes: Sequence[str] = (),
    actuators: ActuatorModel | None = None,
) -> CapabilityAnalysis:
    """The capability analysis from precomputed dynamics terms (plain arrays).

    Parameters
    ----------
    terms : DynamicsTerms
    tau_min, tau_max : (n,) array_like
        Peak torque limits.
    direction : (m,) array_like, optional
        Direction for the directional capability.
    robot : str
        Name recorded in the result.
    task_scale : (m,) array_like, optional
        Positive weights under which r* and the margin are measured
        (:attr:`~dynmanip.robot.Robot.task_scale`); Euclidean by default.
    task_axes : sequence of str, optional
        Names of the task components, recorded in the result.
    actuators : ActuatorModel, optional
        Torque-speed lines, friction and speed limits (:mod:`dynmanip.actuators`),
        applied at ``terms.qd``; ideal actuators by default.
    """
    stack, lo, hi, d, act, units = _user_terms(
        terms, tau_min, tau_max, direction, actuators, task_scale
    )
    result, a = _evaluate(stack, lo, hi, d, act, units)
    return _single(result, stack[0], robot, d, a, units, tuple(task_axes))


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
    units = radius_units(robot)
    terms = robot.batch_terms(q[None], qd[None], check_input=False)
    own = isinstance(robot, Robot)  # the adapter's terms: right shapes, C-ordered float64
    result, a = _evaluate(terms, lo, hi, d, actuators_of(robot), units, own)
    return _single(result, terms[0], robot.name, d, a, units, robot.task_axes)


def analyze_terms_batch(
    terms: BatchTerms,
    *,
    tau_min: ArrayLike,
    tau_max: ArrayLike,
    direction: ArrayLike | None = None,
    robot: str = "",
    facets: bool = True,
    polytopes: bool = False,
    task_scale: ArrayLike | None = None,
    actuators: ActuatorModel | None = None,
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
    task_scale : (m,) array_like, optional
        As for :func:`analyze_terms`.
    actuators : ActuatorModel, optional
        Applied at ``terms.qd``; ideal actuators by default.
    """
    stack, lo, hi, d, act, units = _user_terms(
        terms, tau_min, tau_max, direction, actuators, task_scale
    )
    parts = _stacks(stack, lo, hi, d, robot, facets, polytopes, act, units)
    return BatchAnalysis.concatenate(parts)


def _stacks(terms: BatchTerms, *args) -> list[BatchAnalysis]:
    """:func:`_batch` of ``terms`` in stacks of at most :data:`KERNEL_STATES` (the kernel's
    work arrays stay in cache: about 10 % faster), errors naming the state by its row."""
    N = len(terms)
    if N <= KERNEL_STATES:
        return [_batch(terms, *args)]
    parts = []
    for start in range(0, N, KERNEL_STATES):
        try:
            parts.append(_batch(terms[start : start + KERNEL_STATES], *args))
        except StateError as exc:
            raise exc.shifted(start, N) from None
    return parts


def _batch(
    terms: BatchTerms,
    lo,
    hi,
    d,
    robot: str,
    facets: bool,
    polytopes: bool = False,
    act=None,
    units: RadiusUnits = _EUCLIDEAN,
) -> BatchAnalysis:
    r, a = _evaluate(terms, lo, hi, d, act, units)
    P = r.polytopes
    shape = a.over_speed.shape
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
        radius_undefined=units.undefined,
        tau_min=np.broadcast_to(a.tau_min, shape),
        tau_max=np.broadcast_to(a.tau_max, shape),
        x_fric=r.x_fric,
        qd_within_limits=~a.over_speed.any(axis=1),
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
    for start, parts in _chunks(robot, Q, QD, direction, chunk_size, facets, polytopes):
        if len(Q):  # no states, no chunk (the options are checked all the same)
            yield start, BatchAnalysis.concatenate(parts)


def _chunks(robot, Q, QD, direction, chunk_size, facets, polytopes):
    """``(start, parts)`` for consecutive chunks of validated states ``Q, QD``: the kernel
    stacks (:func:`_stacks`) of each, not yet joined.  N = 0 gives one empty chunk."""
    chunk_size = check_count(
        "chunk_size", chunk_size, maximum=MAX_CHUNK_SIZE, why="larger chunks are no faster"
    )
    d = None if direction is None else check_direction("direction", direction, robot.m)
    lo, hi = torque_limits(robot)
    args = (lo, hi, d, robot.name, facets, polytopes, actuators_of(robot), radius_units(robot))
    N = Q.shape[0]
    chunk_size = min(chunk_size, states_per_call(robot.m, robot.n))  # many joints: many facets
    for start in range(0, max(N, 1), chunk_size):
        stop = min(start + chunk_size, N)
        terms = robot.batch_terms(Q[start:stop], QD[start:stop], check_input=False)
        try:
            parts = _stacks(terms, *args)
        except StateError as exc:  # name the state by its row of Q, not of the chunk
            raise exc.shifted(start, N) from None
        yield start, parts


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
    parts = []  # every kernel stack, joined once at the end
    for _, chunk in _chunks(robot, Q, QD, direction, chunk_size, facets, polytopes):
        parts += chunk
        if progress is not None and len(Q):
            progress(sum(len(part) for part in chunk))
    return BatchAnalysis.concatenate(parts)
