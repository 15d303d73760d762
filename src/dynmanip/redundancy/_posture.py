"""Posture search along a self-motion: the configuration with the largest acceleration
along a direction, stationary (polytope corrected for gravity) and moving (corrected for
velocity and gravity, with the self-motion velocity at that configuration)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import (
    MAX_REFINE_LEVELS,
    MAX_REFINE_POINTS,
    check_count,
    check_direction,
    check_matrix,
    check_vector,
)
from ..robot import require_radius
from ..zonotope import Zonotope
from ._continuation import newton
from ._null_space import check_index, check_speed, self_motion_velocity

__all__ = [
    "PostureOptimum",
    "PostureSearch",
    "exit_saturation",
    "posture_search",
    "refine_posture",
]


def exit_saturation(polytope: Zonotope, direction: ArrayLike) -> NDArray[np.int8]:
    """Which torque limits are active where the ray ``t d`` (t >= 0) leaves the polytope.

    At the exit point ``t* d`` (:func:`~dynmanip.capability.directional_capability`)
    the ray crosses a facet with outward normal ``nu``; the torques that reach
    that facet are ``tau_j`` at its upper limit where ``nu . g_j > 0``, at its
    lower limit where ``nu . g_j < 0``, and free where the generator ``g_j``
    lies in the facet.  When the exit point moves through a vertex of the
    polytope the pattern changes: the active torque constraint changes.

    Parameters
    ----------
    polytope : Zonotope
        E.g. an :class:`~dynmanip.capability.AccelerationPolytope`, whose
        generator ``j`` is joint ``j``'s column of ``J M^-1 L``.
    direction : (m,) array_like

    Returns
    -------
    (n_generators,) int8 ndarray
        +1 (at ``tau_max``), -1 (at ``tau_min``) or 0 (free) for each joint;
        all zeros when no facet is crossed (the ray misses a flat polytope or
        never leaves it).
    """
    d = check_direction("direction", direction, polytope.dim)
    G = polytope.generators
    out = np.zeros(G.shape[1], dtype=np.int8)
    if polytope.is_flat or G.shape[1] == 0:
        return out
    a = polytope.normals @ d
    along = a > 1e-12
    if not along.any():
        return out
    idx = np.flatnonzero(along)[np.argmin(polytope.offsets[along] / a[along])]
    proj = polytope.normals[idx] @ G
    scale = np.linalg.norm(G, axis=0)
    keep = np.abs(proj) > 1e-9 * np.maximum(scale, 1e-300)
    out[keep] = np.sign(proj[keep]).astype(np.int8)
    return out


@dataclass(frozen=True)
class _Eval:
    """The directional capability at one configuration, at rest and moving."""

    qd: NDArray[np.float64]
    static: float
    moving: float
    static_active: NDArray[np.int8]
    moving_active: NDArray[np.int8]
    static_margin: float
    moving_margin: float


def _evaluate(robot, qs, d, drive, speed, conditions=("static", "moving")) -> list[_Eval]:
    """Directional capability at each configuration of ``qs (k, n)``, at rest and moving with
    the self-motion velocity there: a batched analysis (the kernel of
    :func:`~dynmanip.analyze_batch`) per condition asked for; the others are NaN."""
    from ..analysis import analyze_terms_batch
    from ..robot import actuators_of

    k, n = qs.shape
    limits = {"tau_min": robot.tau_min, "tau_max": robot.tau_max, "direction": d}
    limits["actuators"] = actuators_of(robot)  # torque-speed lines and friction at each qd
    rest = robot.batch_terms(qs)
    static_accel, static_margin = np.full(k, np.nan), np.full(k, np.nan)
    static_active = np.zeros((k, n), dtype=np.int8)
    if "static" in conditions:
        static = analyze_terms_batch(rest, **limits, facets=False, polytopes=True)
        static_accel, static_margin = static.directional, static.margin
        static_active = _exits(static, d)
    qd = np.full((k, n), np.nan)
    for i, J in enumerate(rest.J):
        try:
            qd[i] = self_motion_velocity(J, drive, speed)
        except ValueError:  # singular here, or the drive joint turns back exactly here
            pass
    ok = np.flatnonzero(np.isfinite(qd).all(axis=1))
    moving_accel, moving_margin = np.full(k, np.nan), np.full(k, np.nan)
    moving_active = np.zeros((k, n), dtype=np.int8)
    if ok.size and "moving" in conditions:
        moving = analyze_terms_batch(
            robot.batch_terms(qs[ok], qd[ok]), **limits, facets=False, polytopes=True
        )
        moving_accel[ok], moving_margin[ok] = moving.directional, moving.margin
        moving_active[ok] = _exits(moving, d)
    return [
        _Eval(qd[i], float(static_accel[i]), float(moving_accel[i]), static_active[i],
              moving_active[i], float(static_margin[i]), float(moving_margin[i]))
        for i in range(k)
    ]  # fmt: skip


def _exits(res, d) -> NDArray[np.int8]:
    """:func:`exit_saturation` of each analysed polytope (zeros where the ray misses it)."""
    out = np.zeros((len(res), res.q.shape[1]), dtype=np.int8)
    for i in np.flatnonzero(np.isfinite(res.directional)):
        out[i] = exit_saturation(res.polytopes.item(i), d)
    return out


@dataclass(frozen=True)
class PostureOptimum:
    """The best configuration along a self-motion for one condition.

    Attributes
    ----------
    condition : str
        ``"static"`` (robot at rest: polytope corrected for gravity) or
        ``"moving"`` (moving with the self-motion velocity: corrected for
        velocity and gravity).
    q : (n,) ndarray
        The configuration.
    qd : (n,) ndarray
        Self-motion velocity there (drive joint at the search's speed).
    accel : float
        Largest acceleration along the direction in this condition, m/s^2.
    accel_other : float
        The same quantity at ``q`` in the other condition (NaN when the ray
        misses the polytope there).
    active : (n,) int8 ndarray
        Torque saturation at the exit point (:func:`exit_saturation`).
    margin : float
        Signed margin of zero acceleration in this condition's polytope
        (:func:`~dynmanip.capability.signed_margin`): negative means the arm
        cannot keep the end-effector from accelerating in this state.
    index : int
        Index of the best sample of the search grid.
    grid_accel : float
        ``accel`` at that sample, before refinement.
    refined : bool
        Whether ``q`` came from refining between the neighbours of that
        sample (then ``accel >= grid_accel``).
    """

    condition: str
    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    accel: float
    accel_other: float
    active: NDArray[np.int8]
    margin: float
    index: int
    grid_accel: float
    refined: bool


@dataclass(frozen=True)
class PostureSearch:
    """Directional capability along a self-motion, stationary and moving.

    Attributes
    ----------
    q : (k, n) ndarray
        Configurations searched, in order along the self-motion.
    qd : (k, n) ndarray
        Self-motion velocity at each (``J qd = 0``, ``qd[drive] = speed``);
        NaN rows where it is undefined.
    x : (m,) ndarray
        End-effector position held fixed.
    direction : (m,) ndarray
        Unit direction of the objective.
    drive : int
        Driving joint (0-based).
    speed : float
        Its speed, rad/s.
    static_accel, moving_accel : (k,) ndarray
        Largest acceleration along ``direction`` (m/s^2) at rest (gravity
        only) and moving; NaN where the ray misses the polytope.
    static_active, moving_active : (k, n) int8 ndarray
        Torque saturation at the exit point (:func:`exit_saturation`); a
        change between neighbours means the exit point crossed a vertex.
    static_margin, moving_margin : (k,) ndarray
        Signed margin of zero acceleration in each polytope, m/s^2.
    static_best, moving_best : PostureOptimum or None
        The best configuration in each condition (None when the ray misses
        the polytope everywhere).
    """

    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    x: NDArray[np.float64]
    direction: NDArray[np.float64]
    drive: int
    speed: float
    static_accel: NDArray[np.float64]
    moving_accel: NDArray[np.float64]
    static_active: NDArray[np.int8]
    moving_active: NDArray[np.int8]
    static_margin: NDArray[np.float64]
    moving_margin: NDArray[np.float64]
    static_best: PostureOptimum | None
    moving_best: PostureOptimum | None

    @property
    def ratio(self) -> float:
        """``moving_best.accel / static_best.accel`` (NaN if either is missing)."""
        if self.static_best is None or self.moving_best is None:
            return float("nan")
        return self.moving_best.accel / self.static_best.accel

    def to_dict(self) -> dict:
        """The optima as JSON-ready values (the keys of ``dynmanip posture --json``)."""

        def opt(o: PostureOptimum | None, key: str) -> dict:
            if o is None:
                return {f"{key}_q": None, f"{key}_accel": None, f"{key}_qd": None}
            return {
                f"{key}_q": o.q.tolist(),
                f"{key}_accel": o.accel,
                f"{key}_qd": o.qd.tolist(),
                f"{key}_margin": o.margin,
                f"{key}_active": o.active.tolist(),
                f"{key}_grid_accel": o.grid_accel,
                f"{key}_refined": o.refined,
            }

        s, mv = self.static_best, self.moving_best
        return {
            "x": self.x.tolist(),
            "direction": self.direction.tolist(),
            "drive": self.drive,
            "speed": self.speed,
            "points": int(self.q.shape[0]),
            **opt(s, "static_best"),
            **opt(mv, "moving_best"),
            "moving_at_static_best": None if s is None else s.accel_other,
            "static_at_moving_best": None if mv is None else mv.accel_other,
            "ratio": self.ratio,
        }


def _finite_or_nan(v: float) -> float:
    return float(v) if np.isfinite(v) else float("nan")


def posture_search(
    robot,
    q: ArrayLike,
    direction: ArrayLike,
    *,
    drive: int = 0,
    speed: float = 1.0,
    x: ArrayLike | None = None,
    refine: bool = True,
    refine_levels: int = 6,
    refine_points: int = 12,
) -> PostureSearch:
    """Search a sampled self-motion for the best posture along a direction.

    At every configuration ``q_i`` the largest acceleration along ``d``
    (:func:`~dynmanip.capability.directional_capability`) is evaluated twice:
    *stationary*, with the polytope corrected for gravity only (``qd = 0``),
    and *moving*, with the polytope corrected for velocity and gravity at the
    self-motion velocity ``qd_i = self_motion_velocity(J(q_i), drive, speed)``.

    With ``refine`` the best sample of each condition is refined: points on
    the chords to its neighbours are projected back onto the end-effector
    position (:func:`project_to_position`), the best of them is kept and the
    bracket shrinks around it, ``refine_levels`` times.  This resolves kinks
    (local maxima where the exit point crosses a polytope vertex) and narrow
    peaks to about ``h (2 / refine_points)^refine_levels`` for grid step ``h``,
    but it cannot find a peak the grid did not sample at all.

    Parameters
    ----------
    robot : Robot
    q : (k, n) array_like
        Configurations along a self-motion, in order
        (:meth:`Planar3SelfMotion.configurations`, :attr:`SelfMotionCurve.q`).
    direction : (m,) array_like
        Direction of the objective, e.g. ``[-1, 0]`` (leftward); normalized.
    drive : int, default 0
        Driving joint (0-based) of the self-motion velocity.
    speed : float, default 1.0
        Its speed in rad/s.
    x : (m,) array_like, optional
        End-effector position of the self-motion; ``x(q[0])`` by default.
    refine : bool, default True
    refine_levels, refine_points : int
        Refinement depth (0 to 50) and points per level (1 to 1000).

    Returns
    -------
    PostureSearch

    Raises
    ------
    ValueError
        For a zero direction, a drive joint out of range, a non-finite speed
        or configurations of the wrong shape.
    """
    require_radius(robot, "posture_search")
    qs = check_matrix("q", q, (None, robot.n))
    if qs.shape[0] == 0:
        raise ValueError("q must contain at least one configuration")
    d = check_direction("direction", direction, robot.m)
    drive = check_index("drive", drive, robot.n)
    speed = check_speed(speed)
    refine_levels, refine_points = _check_refinement(
        "refine_levels", refine_levels, "refine_points", refine_points
    )
    x0 = robot.position(qs[0]) if x is None else check_vector("x", x, robot.m)
    evals = _evaluate(robot, qs, d, drive, speed)
    st = np.array([e.static for e in evals])
    mv = np.array([e.moving for e in evals])
    best: dict[str, PostureOptimum | None] = {}
    for cond, vals in (("static", st), ("moving", mv)):
        if not np.any(np.isfinite(vals)):
            best[cond] = None
            continue
        k = int(np.nanargmax(vals))
        best[cond] = _optimum(
            robot,
            qs,
            k,
            float(vals[k]),
            x0,
            d,
            drive,
            speed,
            cond,
            refine_levels if refine else 0,
            refine_points,
        )
    return PostureSearch(
        q=qs,
        qd=np.array([e.qd for e in evals]),
        x=x0,
        direction=d,
        drive=drive,
        speed=speed,
        static_accel=st,
        moving_accel=mv,
        static_active=np.array([e.static_active for e in evals]),
        moving_active=np.array([e.moving_active for e in evals]),
        static_margin=np.array([e.static_margin for e in evals]),
        moving_margin=np.array([e.moving_margin for e in evals]),
        static_best=best["static"],
        moving_best=best["moving"],
    )


def refine_posture(
    robot,
    q: ArrayLike,
    index: int,
    direction: ArrayLike,
    *,
    condition: str,
    drive: int = 0,
    speed: float = 1.0,
    x: ArrayLike | None = None,
    levels: int = 6,
    points: int = 12,
) -> PostureOptimum:
    """Refine the sample ``q[index]`` of a self-motion towards a local maximum.

    The step that :func:`posture_search` applies to its best samples, for any
    chosen sample: points on the chords from ``q[index]`` to its neighbours
    are projected back onto the end-effector position, the best one is kept
    and the bracket shrinks around it, ``levels`` times.

    Parameters
    ----------
    robot : Robot
    q : (k, n) array_like
        Configurations along a self-motion, in order.
    index : int
        The sample to start from.
    direction : (m,) array_like
    condition : {"static", "moving"}
        Which capability to maximize.
    drive, speed, x
        As for :func:`posture_search`.
    levels, points : int
        Refinement depth (0 to 50; ``levels=0``: no refinement) and points per level
        (1 to 1000).

    Returns
    -------
    PostureOptimum
    """
    qs = check_matrix("q", q, (None, robot.n))
    index = check_index("index", index, qs.shape[0])
    if condition not in ("static", "moving"):
        raise ValueError(f"condition must be 'static' or 'moving', got {condition!r}")
    d = check_direction("direction", direction, robot.m)
    drive = check_index("drive", drive, robot.n)
    speed = check_speed(speed)
    levels, points = _check_refinement("levels", levels, "points", points)
    x0 = robot.position(qs[0]) if x is None else check_vector("x", x, robot.m)
    (e,) = _evaluate(robot, qs[index : index + 1], d, drive, speed)
    return _optimum(
        robot, qs, index, _value(e, condition), x0, d, drive, speed, condition, levels, points
    )


def _check_refinement(levels_name: str, levels, points_name: str, points) -> tuple[int, int]:
    """Refinement depth in [0, MAX_REFINE_LEVELS] and points per level in [1, MAX_REFINE_POINTS]."""
    why = "finer than double precision long before"
    levels = check_count(levels_name, levels, minimum=0, maximum=MAX_REFINE_LEVELS, why=why)
    points = check_count(points_name, points, maximum=MAX_REFINE_POINTS, why=why)
    return levels, points


def _optimum(robot, qs, k, grid_value, x0, d, drive, speed, cond, levels, points):
    qb = qs[k]
    refined = False
    if levels > 0 and qs.shape[0] > 1:
        qr, vr = _refine(robot, qs, k, x0, d, drive, speed, cond, levels, points)
        if qr is not None and vr > grid_value:
            qb, refined = qr, True
    (eb,) = _evaluate(robot, np.array([qb], dtype=float), d, drive, speed)  # both conditions
    other = "moving" if cond == "static" else "static"
    return PostureOptimum(
        condition=cond,
        q=np.array(qb, dtype=float),
        qd=eb.qd,
        accel=_finite_or_nan(_value(eb, cond)),
        accel_other=_finite_or_nan(_value(eb, other)),
        active=eb.static_active if cond == "static" else eb.moving_active,
        margin=eb.static_margin if cond == "static" else eb.moving_margin,
        index=int(k),
        grid_accel=_finite_or_nan(grid_value),
        refined=refined,
    )


def _value(e: _Eval, cond: str) -> float:
    v = e.static if cond == "static" else e.moving
    return v if np.isfinite(v) else -np.inf


def _refine(robot, qs, k, x0, d, drive, speed, cond, levels, points):
    """Shrinking-bracket search around sample k on the curve through its neighbours."""
    left = qs[max(k - 1, 0)]
    right = qs[min(k + 1, len(qs) - 1)]
    centre = qs[k]
    best_q, best_v = None, -np.inf
    for _ in range(int(levels)):
        # A polyline left -> centre -> right, sampled evenly in its parameter.
        ts = np.linspace(-1.0, 1.0, int(points) + 1)
        cands = [
            centre + t * (centre - left) if t < 0 else centre + t * (right - centre) for t in ts
        ]
        projected = [newton(robot, c, x0, 1e-11, 30) for c in cands]
        on_curve = [i for i, (_, ok) in enumerate(projected) if ok]
        values = np.full(len(cands), -np.inf)
        if on_curve:
            on = np.array([projected[i][0] for i in on_curve])
            evals = _evaluate(robot, on, d, drive, speed, conditions=(cond,))  # only cond's
            values[on_curve] = [_value(e, cond) for e in evals]
        j = int(np.argmax(values))
        if not np.isfinite(values[j]):
            break
        if values[j] > best_v:
            best_q, best_v = projected[j][0], values[j]
        centre = projected[j][0]
        left = projected[max(j - 1, 0)][0]
        right = projected[min(j + 1, len(projected) - 1)][0]
    return best_q, best_v
