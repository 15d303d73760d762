"""Batched capability analysis: thousands to millions of states at once.

:func:`analyze_batch` is :func:`dynmanip.analysis.analyze` for arrays of
states ``Q (N, n)``, ``QD (N, n)``.  The dynamics terms come from the robot
one state at a time (:meth:`dynmanip.robot.Robot.batch_terms`, a tight loop
over pinocchio); everything after that is array arithmetic across states:

* one batched solve gives ``J M^-1`` for every state, hence ``x_vel``
  (Eq. 6), ``x_grav`` (Eq. 7) and the generators ``J M^-1 L`` of the
  acceleration polytope (Eq. 12);
* one batched SVD gives the rank of every polytope and the radii and axes of
  every weighted dynamic manipulability ellipsoid (Eqs. 13-17);
* :func:`dynmanip.zonotope.generic_facets` gives every facet, with batched
  cross products for the 3-D facet normals and batched support sums for the
  offsets; the signed margin, r* and the directional capability follow from
  the facets by reductions.

Packed facets
-------------
A polytope of ``k = n`` generators in generic position has ``2 n`` facets in
2-D and ``n (n - 1)`` in 3-D, always in the order :func:`dynmanip.zonotope.zonotope`
returns them.  States that are *not* in generic position (a zero or two
parallel generators, three coplanar ones in 3-D, or a rank-deficient
``J M^-1 L`` at a singularity) are rare; for them the single-state
:func:`~dynmanip.zonotope.zonotope` is called (facets only), and they may have fewer facets
(parallel generators merge) or extra equality pairs (a flat polytope).  All
states are packed into arrays of a fixed width
``F = dynmanip.zonotope.max_facet_count(m, n)``: row ``i`` holds
``facet_count[i]`` facets and NaN after them.

Signed margin
-------------
As in :func:`dynmanip.capability.signed_margin`: the slack ``min_i d_i`` when
zero acceleration lies inside (that is r*), and minus the Euclidean distance to
the polytope when it lies outside.  For generic states the distance is the
smallest distance to a facet -- a segment in 2-D, a parallelogram in 3-D --
computed in closed form across states; degenerate states use the
single-state code (bounded-variable least squares).

Memory
------
States are processed in chunks of ``chunk_size``; the working memory is
``O(chunk_size n^2)``.  The result holds ``O(N F m)`` floats for the facets
(pass ``facets=False`` to drop them), and :func:`iter_analyze_batch` yields
one chunk's result at a time for inputs that do not fit in memory at all.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import check_direction, check_matrix, check_torque_limits
from .capability import signed_margin
from .dynamics import BatchTerms, _check_positive_definite, _check_symmetric
from .zonotope import RANK_RTOL, GenericFacets, _zonotope, generic_facets, max_facet_count

__all__ = [
    "BatchAnalysis",
    "analyze_batch",
    "analyze_terms_batch",
    "iter_analyze_batch",
    "DEFAULT_CHUNK_SIZE",
]

DEFAULT_CHUNK_SIZE = 4096
"""States per chunk: large enough to amortize numpy's per-call cost, small
enough that a chunk of a 7-joint arm's work arrays stays in a few MB."""


@dataclass(frozen=True)
class BatchAnalysis:
    """Acceleration capability at N states, as arrays (one row per state).

    The fields are those of :class:`dynmanip.analysis.CapabilityAnalysis`,
    stacked; units m/s^2 unless stated.

    Attributes
    ----------
    robot : str
        Robot name.
    q, qd : (N, n) ndarray
        The states.
    x : (N, m) ndarray
        End-effector positions in m.
    x_vel, x_grav, x_bias : (N, m) ndarray
        Biases of Eqs. (6), (7) and (12).
    center : (N, m) ndarray
        Centre of each acceleration polytope (and of its ellipsoid):
        ``x_bias + J M^-1 (tau_min + tau_max) / 2``.
    radius : (N,) ndarray
        Acceleration radius r* (``max(0, margin)``).
    margin : (N,) ndarray
        Signed distance from zero acceleration to the polytope boundary.
    direction : (m,) ndarray or None
        Unit direction of the directional capability, when asked for.
    directional : (N,) ndarray or None
        Largest t with ``t * direction`` in the polytope; NaN where the line
        misses the polytope.  None without a direction.
    ellipsoid_radii : (N, m) ndarray
        Semi-axes of the weighted dynamic manipulability ellipsoid, non-increasing.
    ellipsoid_axes : (N, m, m) ndarray
        Its unit principal axes, one per row, each with its largest-magnitude
        component positive (as :func:`dynmanip.ellipsoid.ellipsoid_from_map`).
        The ellipsoid is centred on ``center``; the gravity-only ellipsoid of
        :func:`~dynmanip.analysis.analyze` has the same radii and axes and the
        centre ``center - x_vel``.
    rank : (N,) int ndarray
        Dimension of each polytope (< m where it is flat).
    facet_count : (N,) int ndarray
        Number of facets of each polytope.
    normals : (N, F, m) ndarray or None
        Unit outward facet normals, ``normals[i, :facet_count[i]]``; NaN after.
    offsets : (N, F) ndarray or None
        Facet offsets: polytope i is ``{a : normals[i] @ a <= offsets[i]}``.
    generic : (N,) bool ndarray
        True where the state's generators were in generic position (computed
        across states); False where the single-state code was used.
    """

    robot: str
    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    x: NDArray[np.float64]
    x_vel: NDArray[np.float64]
    x_grav: NDArray[np.float64]
    x_bias: NDArray[np.float64]
    center: NDArray[np.float64]
    radius: NDArray[np.float64]
    margin: NDArray[np.float64]
    direction: NDArray[np.float64] | None
    directional: NDArray[np.float64] | None
    ellipsoid_radii: NDArray[np.float64]
    ellipsoid_axes: NDArray[np.float64]
    rank: NDArray[np.int64]
    facet_count: NDArray[np.int64]
    normals: NDArray[np.float64] | None
    offsets: NDArray[np.float64] | None
    generic: NDArray[np.bool_]

    def __len__(self) -> int:
        return int(self.q.shape[0])

    def columns(self, axis_names: Sequence[str] | None = None) -> dict[str, NDArray]:
        """Per-state columns for a CSV: name -> (N,) array (q, qd, x, biases, r*, margin, ...).

        Parameters
        ----------
        axis_names : sequence of str, optional
            Names of the task axes, e.g. ``["x", "z"]`` for a robot with
            ``axes == (0, 2)`` (``["xyz"[a] for a in robot.axes]``).  By default
            "x", "y", "z" in order for m <= 3, else 1..m.
        """
        cols: dict[str, NDArray] = {}
        for j in range(self.q.shape[1]):
            cols[f"q{j + 1}"] = self.q[:, j]
        for j in range(self.qd.shape[1]):
            cols[f"qd{j + 1}"] = self.qd[:, j]
        m = self.x.shape[1]
        if axis_names is not None:
            if len(axis_names) != m:
                raise ValueError(f"axis_names must have {m} entries, got {list(axis_names)}")
            axes = list(axis_names)
        else:
            axes = "xyz"[:m] if m <= 3 else None
        for name in ("x", "x_vel", "x_grav", "x_bias"):
            arr = getattr(self, name)
            for j in range(arr.shape[1]):
                cols[f"{name}_{axes[j] if axes else j + 1}"] = arr[:, j]
        cols["x_vel_norm"] = np.linalg.norm(self.x_vel, axis=1)
        cols["x_grav_norm"] = np.linalg.norm(self.x_grav, axis=1)
        cols["radius"] = self.radius
        cols["margin"] = self.margin
        if self.directional is not None:
            cols["directional"] = self.directional
        for j in range(self.ellipsoid_radii.shape[1]):
            cols[f"ellipsoid_radius_{j + 1}"] = self.ellipsoid_radii[:, j]
        cols["rank"] = self.rank
        return cols


def _check_states(robot, Q: ArrayLike, QD: ArrayLike | None):
    Q = check_matrix("Q", Q, (None, robot.n))
    if QD is None:
        QD = np.zeros_like(Q)
    else:
        QD = check_matrix("QD", QD, (None, robot.n))
        if QD.shape != Q.shape:
            raise ValueError(f"QD must have the shape of Q {Q.shape}, got {QD.shape}")
    return Q, QD


def _check_chunk_size(chunk_size: int) -> int:
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, (int, np.integer)):
        raise ValueError(f"chunk_size must be a positive integer, got {chunk_size!r}")
    if chunk_size < 1:
        raise ValueError(f"chunk_size must be a positive integer, got {chunk_size}")
    return int(chunk_size)


def iter_analyze_batch(
    robot,
    Q: ArrayLike,
    QD: ArrayLike | None = None,
    *,
    direction: ArrayLike | None = None,
    chunk_size: int = DEFAULT_CHUNK_SIZE,
    facets: bool = True,
) -> Iterator[tuple[int, BatchAnalysis]]:
    """Yield ``(start, result)`` for consecutive chunks of the states.

    ``result`` covers rows ``start : start + len(result)`` of ``Q``; only one
    chunk's arrays are alive at a time.  Parameters as :func:`analyze_batch`.
    """
    Q, QD = _check_states(robot, Q, QD)
    chunk_size = _check_chunk_size(chunk_size)
    d = None if direction is None else check_direction("direction", direction, robot.m)
    for start in range(0, Q.shape[0], chunk_size):
        stop = min(start + chunk_size, Q.shape[0])
        terms = robot.batch_terms(Q[start:stop], QD[start:stop])
        yield (
            start,
            analyze_terms_batch(
                terms,
                tau_min=robot.tau_min,
                tau_max=robot.tau_max,
                direction=d,
                robot=robot.name,
                facets=facets,
            ),
        )


def analyze_batch(
    robot,
    Q: ArrayLike,
    QD: ArrayLike | None = None,
    *,
    direction: ArrayLike | None = None,
    chunk_size: int = DEFAULT_CHUNK_SIZE,
    facets: bool = True,
    progress: Callable[[int], object] | None = None,
) -> BatchAnalysis:
    """The capability analysis of :func:`~dynmanip.analysis.analyze` at N states.

    Parameters
    ----------
    robot : Robot
    Q : (N, n) array_like
        Joint positions, one state per row.
    QD : (N, n) array_like, optional
        Joint velocities; zero (at rest) by default.
    direction : (m,) array_like, optional
        Task-space direction for the directional capability.
    chunk_size : int, default 4096
        States per chunk; bounds the working memory.
    facets : bool, default True
        Keep the packed facets (``normals``, ``offsets``); False saves
        ``N F (m + 1)`` floats when only the scalar measures are wanted.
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
    Q, QD = _check_states(robot, Q, QD)
    parts = []
    for _, part in iter_analyze_batch(
        robot, Q, QD, direction=direction, chunk_size=chunk_size, facets=facets
    ):
        parts.append(part)
        if progress is not None:
            progress(len(part))
    if not parts:  # N = 0
        terms = robot.batch_terms(Q, QD)
        return analyze_terms_batch(
            terms,
            tau_min=robot.tau_min,
            tau_max=robot.tau_max,
            direction=direction,
            robot=robot.name,
            facets=facets,
        )
    return parts[0] if len(parts) == 1 else _concatenate(parts)


def _concatenate(parts: list[BatchAnalysis]) -> BatchAnalysis:
    first = parts[0]
    fields = {}
    for name in first.__dataclass_fields__:
        value = getattr(first, name)
        if name in ("robot", "direction") or value is None:
            fields[name] = value
        else:
            fields[name] = np.concatenate([getattr(p, name) for p in parts])
    return BatchAnalysis(**fields)


def _check_batch_terms(terms: BatchTerms) -> None:
    """Finite terms and symmetric positive definite mass matrices, or a ValueError naming the state.

    The single-state path checks the same (:func:`dynmanip.dynamics.torque_to_acceleration`,
    :func:`dynmanip.dynamics.dynamics_terms`); here it is one vectorized pass per chunk.
    """
    if len(terms) == 0:
        return
    for name in ("M", "C", "G", "J", "jdot_qdot"):
        arr = getattr(terms, name)
        bad = ~np.isfinite(arr.reshape(arr.shape[0], -1)).all(axis=1)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            hint = (
                " (qd too large: the velocity terms overflow)" if name in ("C", "jdot_qdot") else ""
            )
            raise ValueError(f"state {i}: {name} is not finite{hint}")
    M = terms.M
    # Detect across the stack; name the first bad state with the single-state checks'
    # own messages (and thresholds, which the detection mirrors).
    scale = np.maximum(1.0, np.abs(M).max(axis=(1, 2)))
    asym = np.abs(M - np.swapaxes(M, 1, 2)).max(axis=(1, 2)) > 1e-9 * scale
    with np.errstate(invalid="ignore"):
        try:
            diag = np.diagonal(np.linalg.cholesky(M), axis1=1, axis2=2)
            not_pd = ~(diag.min(axis=1) > 1e-7 * diag.max(axis=1))  # NaN pivots count as bad
        except np.linalg.LinAlgError:  # numpy raises for the whole stack
            not_pd = np.ones(M.shape[0], bool)
    for i in np.flatnonzero(asym | not_pd):
        try:
            _check_symmetric(M[i])
            _check_positive_definite(M[i])
        except ValueError as exc:
            raise ValueError(f"state {int(i)}: {exc}") from None


def analyze_terms_batch(
    terms: BatchTerms,
    *,
    tau_min: ArrayLike,
    tau_max: ArrayLike,
    direction: ArrayLike | None = None,
    robot: str = "",
    facets: bool = True,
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
    """
    M, J = terms.M, terms.J
    N, m, n = J.shape
    lo, hi = check_torque_limits(n, tau_min=tau_min, tau_max=tau_max)
    d = None if direction is None else check_direction("direction", direction, m)
    half, mid = 0.5 * (hi - lo), 0.5 * (lo + hi)

    _check_batch_terms(terms)
    JMinv = np.swapaxes(np.linalg.solve(M, np.swapaxes(J, 1, 2)), 1, 2)  # (N, m, n)
    x_vel = terms.jdot_qdot - (JMinv @ terms.C[:, :, None])[:, :, 0]
    x_grav = -(JMinv @ terms.G[:, :, None])[:, :, 0]
    x_bias = x_vel + x_grav
    gens = JMinv * half
    center = x_bias + JMinv @ mid

    # One SVD per state: the polytope's rank and the ellipsoid (same map J M^-1 L).
    U, s, _ = np.linalg.svd(gens, full_matrices=n < m)
    radii = np.zeros((N, m))
    radii[:, : s.shape[1]] = s
    axes = np.swapaxes(U, 1, 2).copy()
    lead = np.argmax(np.abs(axes), axis=2)
    axes *= np.sign(np.take_along_axis(axes, lead[:, :, None], axis=2))
    s0 = s[:, :1] if s.shape[1] else np.zeros((N, 1))
    scale = np.sqrt(np.max(np.sum(gens * gens, axis=1), axis=1, initial=0.0))
    rank = np.where(scale == 0.0, 0, np.sum(s > RANK_RTOL * s0, axis=1))
    tol = RANK_RTOL * scale
    tolerance = RANK_RTOL * np.maximum(np.maximum(1.0, scale), np.abs(center).max(axis=1))

    f = generic_facets(gens, tol)
    generic = f.ok & (rank == m)
    F = max_facet_count(m, n)
    Fg = f.normals.shape[1]
    normals = np.full((N, F, m), np.nan)
    offsets = np.full((N, F), np.nan)
    normals[:, :Fg] = f.normals
    offsets[:, :Fg] = f.offsets + (f.normals @ center[:, :, None])[:, :, 0]
    facet_count = np.full(N, Fg, dtype=np.int64)

    # Signed margin of generic states (see the module docstring).
    slack = offsets[:, :Fg].min(axis=1, initial=np.inf)
    margin = np.where(slack > tolerance, slack, -0.0)
    outside = generic & (slack < -tolerance)
    if outside.any():
        margin[outside] = -_distance_to_boundary(f, center, outside, m)

    # Degenerate states: the single-state code, packed.
    for i in np.flatnonzero(~generic):
        z = _zonotope(gens[i], center[i], with_vertices=False)
        k = z.normals.shape[0]
        normals[i] = np.nan
        offsets[i] = np.nan
        normals[i, :k] = z.normals
        offsets[i, :k] = z.offsets
        facet_count[i] = k
        rank[i] = z.rank
        margin[i] = signed_margin(z)

    directional = None if d is None else _directional(normals, offsets, d, tolerance)
    return BatchAnalysis(
        robot=robot,
        q=terms.q,
        qd=terms.qd,
        x=terms.x,
        x_vel=x_vel,
        x_grav=x_grav,
        x_bias=x_bias,
        center=center,
        radius=np.maximum(margin, 0.0) + 0.0,  # + 0.0: no -0.0 on the boundary
        margin=margin,
        direction=d,
        directional=directional,
        ellipsoid_radii=radii,
        ellipsoid_axes=axes,
        rank=rank.astype(np.int64),
        facet_count=facet_count,
        normals=normals if facets else None,
        offsets=offsets if facets else None,
        generic=generic,
    )


def _directional(normals, offsets, d, tolerance) -> NDArray[np.float64]:
    """:func:`dynmanip.capability.directional_capability` across states; NaN for None."""
    valid = ~np.isnan(offsets)
    a = normals @ d
    b = offsets
    tol = tolerance[:, None]
    eps = 1e-12
    along = valid & (a > eps)
    against = valid & (a < -eps)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = b / a
    miss = np.any(valid & ~along & ~against & (b < -tol), axis=1)
    upper = np.min(np.where(along, ratio, np.inf), axis=1)
    lower = np.max(np.where(against, ratio, -np.inf), axis=1)
    with np.errstate(invalid="ignore"):  # inf - inf where a polytope has no facet along d
        miss |= lower > upper + tolerance * (1.0 + np.abs(upper))
    return np.where(miss, np.nan, upper)


def _distance_to_boundary(f: GenericFacets, center, rows, m: int) -> NDArray[np.float64]:
    """Distance from the origin to the boundary of generic polytopes ``rows``.

    2-D: the smallest distance to an edge segment.  3-D: the smallest distance
    to a facet parallelogram ``c_f + alpha h_i + beta h_j``, |alpha|, |beta| <= 1,
    by the unconstrained 2x2 least-squares solution where it lies in the box
    and otherwise the best of the four clamped edge solutions.
    """
    H = f.generators[rows]
    c = center[rows]
    if m == 1:  # the segment [c - h, c + h]
        return np.abs(c[:, 0]) - np.abs(H[:, 0, :]).sum(axis=1)
    if m == 2:
        edges = np.concatenate([2 * H, -2 * H], axis=2)  # (R, 2, 2k), CCW walk
        start = c - H.sum(axis=2)
        steps = np.cumsum(edges, axis=2) - edges  # vertex i = start + sum of edges before it
        verts = start[:, :, None] + steps
        ee = np.sum(edges * edges, axis=1)
        t = np.clip(-np.sum(verts * edges, axis=1) / ee, 0.0, 1.0)
        near = verts + t[:, None, :] * edges
        return np.sqrt(np.sum(near * near, axis=1)).min(axis=1)
    # 3-D: facet p (pair i < j) with sign +-1 has centre c +- sum_{l != i,j} sign(n.h_l) h_l.
    k = H.shape[2]
    ii, jj = np.triu_indices(k, 1)
    S = np.where(f.in_plane[rows], 0.0, np.sign(f.proj[rows]))  # (R, P, k)
    shift = S @ np.swapaxes(H, 1, 2)  # (R, P, 3)
    fc = np.concatenate([c[:, None, :] + shift, c[:, None, :] - shift], axis=1)  # (R, 2P, 3)
    a = np.swapaxes(H[:, :, ii], 1, 2)  # (R, P, 3)
    b = np.swapaxes(H[:, :, jj], 1, 2)
    a = np.concatenate([a, a], axis=1)
    b = np.concatenate([b, b], axis=1)
    aa, bb, ab = (np.sum(u * v, axis=2) for u, v in ((a, a), (b, b), (a, b)))
    fa, fb = np.sum(fc * a, axis=2), np.sum(fc * b, axis=2)

    def dist(al, be):
        p = fc + al[..., None] * a + be[..., None] * b
        return np.sqrt(np.sum(p * p, axis=2))

    det = aa * bb - ab * ab  # > 0: h_i, h_j are not parallel in a generic state
    alpha = (-fa * bb + fb * ab) / det
    beta = (-fb * aa + fa * ab) / det
    inside = (np.abs(alpha) <= 1.0) & (np.abs(beta) <= 1.0)
    best = np.where(inside, dist(np.clip(alpha, -1, 1), np.clip(beta, -1, 1)), np.inf)
    for fixed in (-1.0, 1.0):
        be = np.full_like(aa, fixed)
        al = np.clip(-(fa + fixed * ab) / aa, -1.0, 1.0)
        best = np.minimum(best, dist(al, be))
        al = np.full_like(aa, fixed)
        be = np.clip(-(fb + fixed * ab) / bb, -1.0, 1.0)
        best = np.minimum(best, dist(al, be))
    return best.min(axis=1)
