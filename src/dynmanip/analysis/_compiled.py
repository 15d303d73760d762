"""The kernel's common case, compiled: 3-D tasks whose polytopes are in generic position.

Almost every state of a spatial arm's 3-D task is the same case: a symmetric
positive definite M, a full-rank ``J M^-1 L`` whose generators are pairwise
non-parallel with no third one in a pair's plane, and zero acceleration
strictly inside the polytope.  For that case the whole capability analysis is
a few hundred floating-point operations per state, and numpy's per-call cost
(about a microsecond for each of the hundred array operations of the general
kernel) dominates both one state and a stack.  :func:`evaluate_generic` does it
in one compiled loop over the states (numba), with the formulas of the modules
that own them:

* the test of :func:`dynmanip._validation.check_mass_matrix` (exact symmetry;
  the Cholesky diagonal's spread within ``CONDITION_RTOL``), whose factor then
  gives ``J M^-1`` (:func:`dynmanip.dynamics.acceleration_map`);
* Eqs. (6), (7), (12): the biases, ``J M^-1 L`` and the centre
  (:func:`dynmanip.capability.polytope_generators`), and its range test
  (:func:`dynmanip.capability.out_of_range`);
* the singular values and left singular vectors of ``J M^-1 L`` by one-sided
  Jacobi rotations (of high relative accuracy, like LAPACK's), for the rank and
  the ellipsoid, with the sign convention of
  :func:`dynmanip.ellipsoid.principal_axes`;
* the facets of :mod:`dynmanip.zonotope._zonohedron` in generic position:
  canonically oriented generators, one plane per pair in ``triu`` order,
  ``+n`` then ``-n``, offsets the support function;
* the margin of :func:`dynmanip.capability.margin_batch` for a point inside.

Every state outside the case gets a flag (:data:`FLAGS`) instead of a result,
and :func:`dynmanip.analysis._kernel.evaluate` hands those states to the
general numpy kernel, which also names the input of a state it refuses.  The
results agree with the general kernel's to round-off (about 1e-13 on the
facet normals of a 7-joint arm; the tests check it on seeded states).

numba is imported when this module is, which
:func:`dynmanip.analysis._kernel.compiled_kernel` decides (by default after a
process's first 2048 states, never at ``import dynmanip``).  numba compiles
the loop on first use, once per installation (several seconds), and caches the
machine code beside this file (or in numba's user cache); a later process loads
it in about half a second.
"""

from __future__ import annotations

import functools

import numba
import numpy as np
from numpy.typing import NDArray

from .. import _linalg, _validation, capability
from ..zonotope import _generators, max_facet_count

__all__ = ["FLAGS", "Generic", "evaluate_generic"]

FLAGS = {
    0: "generic: computed here",
    1: "M not exactly symmetric",
    2: "M not positive definite within CONDITION_RTOL",
    3: "J M^-1 L or the centre outside ACCELERATION_RANGE (or not finite)",
    4: "J M^-1 L not of full rank 3",
    5: "a zero generator or two parallel ones",
    6: "a third generator in a pair's plane",
    7: "zero acceleration not strictly inside the polytope",
}
"""Why a state is left to the general kernel (1 and 2: the mass matrix; 3: the range)."""

_JACOBI_TOL = 1e-15  # rotate a pair of rows while their cosine exceeds this
_JACOBI_SWEEPS = 40  # a 3-row Jacobi SVD converges in about 6 sweeps

_jit = numba.njit(cache=True, nogil=True, error_model="numpy")

# The tolerances travel as arguments, read from their modules at every call: numba would bake
# module constants into the machine code it caches, which outlives a change to them.


@_jit
def _cholesky(M, L, condition_rtol) -> int:
    """Lower factor of M into L; 0, or the :data:`FLAGS` code of why M is refused."""
    n = M.shape[0]
    for a in range(n):
        for b in range(a):
            if M[a, b] != M[b, a]:
                return 1
    lowest, highest = np.inf, 0.0
    for a in range(n):
        for b in range(a + 1):
            acc = M[a, b]
            for c in range(b):
                acc -= L[a, c] * L[b, c]
            if a == b:
                if not acc > 0.0:  # also NaN
                    return 2
                L[a, a] = np.sqrt(acc)
            else:
                L[a, b] = acc / L[b, b]
        lowest, highest = min(lowest, L[a, a]), max(highest, L[a, a])
    return 0 if lowest > condition_rtol * highest else 2


@_jit
def _map_rows(L, J, work, out) -> None:
    """``out = J M^-1`` from M's Cholesky factor L, one row of J at a time."""
    m, n = J.shape
    for r in range(m):
        for a in range(n):
            acc = J[r, a]
            for c in range(a):
                acc -= L[a, c] * work[c]
            work[a] = acc / L[a, a]
        for a in range(n - 1, -1, -1):
            acc = work[a]
            for c in range(a + 1, n):
                acc -= L[c, a] * out[r, c]
            out[r, a] = acc / L[a, a]


@_jit
def _left_singular3(A, V, U, s) -> None:
    """Singular values ``s (3,)`` (non-increasing) and left vectors ``U (3, 3)`` of ``A (3, k)``.

    One-sided Jacobi: rotate pairs of rows of A (a copy, overwritten) until
    they are orthogonal; the rotations, accumulated in V, are ``U^T``.
    """
    k = A.shape[1]
    for r in range(3):
        for c in range(3):
            V[r, c] = 1.0 if r == c else 0.0
    for _ in range(_JACOBI_SWEEPS):
        worst = 0.0
        for p in range(2):
            for q in range(p + 1, 3):
                alpha = beta = gamma = 0.0
                for a in range(k):
                    alpha += A[p, a] * A[p, a]
                    beta += A[q, a] * A[q, a]
                    gamma += A[p, a] * A[q, a]
                if gamma == 0.0:
                    continue
                cosine = abs(gamma) / (np.sqrt(alpha) * np.sqrt(beta))  # no overflow
                worst = max(worst, cosine)
                if cosine <= _JACOBI_TOL:
                    continue
                zeta = (beta - alpha) / (2.0 * gamma)
                t = (1.0 if zeta >= 0.0 else -1.0) / (abs(zeta) + np.sqrt(1.0 + zeta * zeta))
                cs = 1.0 / np.sqrt(1.0 + t * t)
                sn = cs * t
                for a in range(k):
                    ap, aq = A[p, a], A[q, a]
                    A[p, a], A[q, a] = cs * ap - sn * aq, sn * ap + cs * aq
                for c in range(3):
                    vp, vq = V[p, c], V[q, c]
                    V[p, c], V[q, c] = cs * vp - sn * vq, sn * vp + cs * vq
        if worst <= _JACOBI_TOL:
            break
    norms = np.empty(3)
    for r in range(3):
        acc = 0.0
        for a in range(k):
            acc += A[r, a] * A[r, a]
        norms[r] = np.sqrt(acc)
    order = np.argsort(-norms)
    for c in range(3):
        s[c] = norms[order[c]]
        for r in range(3):
            U[r, c] = V[order[c], r]


@_jit
def _principal_axes3(U, axes) -> None:
    """One unit axis per row of ``axes``: the columns of U, each with its largest-magnitude
    component positive -- the convention of :func:`dynmanip.ellipsoid.principal_axes`
    (``argmax``: the first of equal magnitudes)."""
    for c in range(3):
        lead = 0
        for r in range(1, 3):
            if abs(U[r, c]) > abs(U[lead, c]):
                lead = r
        sign = 1.0 if U[lead, c] > 0.0 else -1.0 if U[lead, c] < 0.0 else 0.0
        for r in range(3):
            axes[c, r] = U[r, c] * sign


@_jit
def _facets3(
    gens, center, edges, lengths, normals, offsets, rank_rtol, angle_tol
) -> tuple[int, float, float]:
    """Facets of one 3-D zonotope in generic position; ``(flag, slack, tolerance)``.

    ``edges`` gets the canonically oriented generators, the first ``2P = k (k - 1)``
    rows of ``normals`` and ``offsets`` the facets (the centre's shift included).
    """
    k = gens.shape[1]
    longest, shortest = 0.0, np.inf
    for a in range(k):
        lengths[a] = np.sqrt(gens[0, a] ** 2 + gens[1, a] ** 2 + gens[2, a] ** 2)
        longest, shortest = max(longest, lengths[a]), min(shortest, lengths[a])
    if shortest <= rank_rtol * longest:
        return 5, 0.0, 0.0
    for a in range(k):
        # the first clearly non-zero component of the unit generator positive (canonical_signs)
        sign = 1.0
        for r in range(3):
            u = gens[r, a] / lengths[a]
            if abs(u) > rank_rtol:
                sign = 1.0 if u > 0.0 else -1.0
                break
        for r in range(3):
            edges[r, a] = gens[r, a] * sign
    reach = 1.0
    for r in range(3):
        reach = max(reach, abs(center[r]))
    tolerance = rank_rtol * max(longest, reach)  # membership_tolerance
    slack = np.inf
    f = 0
    for a in range(k):
        ua0, ua1, ua2 = edges[0, a] / lengths[a], edges[1, a] / lengths[a], edges[2, a] / lengths[a]
        for b in range(a + 1, k):
            ub0, ub1, ub2 = (
                edges[0, b] / lengths[b],
                edges[1, b] / lengths[b],
                edges[2, b] / lengths[b],
            )
            c0 = ua1 * ub2 - ua2 * ub1
            c1 = ua2 * ub0 - ua0 * ub2
            c2 = ua0 * ub1 - ua1 * ub0
            sine = np.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
            if sine < angle_tol:
                return 5, 0.0, 0.0
            n0, n1, n2 = c0 / sine, c1 / sine, c2 / sine
            support = 0.0
            for l in range(k):  # noqa: E741 - the generator index of the module docstring
                proj = abs(n0 * edges[0, l] + n1 * edges[1, l] + n2 * edges[2, l])
                support += proj
                if l != a and l != b and proj <= angle_tol * lengths[l]:
                    return 6, 0.0, 0.0
            shift = n0 * center[0] + n1 * center[1] + n2 * center[2]
            normals[f, 0], normals[f, 1], normals[f, 2] = n0, n1, n2
            normals[f + 1, 0], normals[f + 1, 1], normals[f + 1, 2] = -n0, -n1, -n2
            offsets[f], offsets[f + 1] = support + shift, support - shift
            slack = min(slack, support + shift, support - shift)
            f += 2
    return 0, slack, tolerance


@_jit
def _in_range(gens, center, limit) -> bool:
    """:func:`dynmanip.capability.out_of_range`, negated, for one state (NaN is out)."""
    peak = 0.0
    for r in range(gens.shape[0]):
        for a in range(gens.shape[1]):
            x = abs(gens[r, a])
            if not x <= limit:
                return False
            peak = max(peak, x)
    if not (peak >= 1.0 / limit or peak == 0.0):
        return False
    for r in range(center.shape[0]):
        if not abs(center[r]) <= limit:
            return False
    return True


@_jit
def _evaluate(
    M, J, C, G, jdq, tau_min, tau_max, friction, has_friction,
    vectors, maps, axes, normals, offsets, whole, generic, scalars, tolerances,
):  # fmt: skip
    rank_rtol, condition_rtol, limit, angle_tol = tolerances
    # the output blocks, in the layout of Generic
    x_vel, x_grav, x_fric, x_bias = vectors[:, 0], vectors[:, 1], vectors[:, 2], vectors[:, 3]
    center, s, gens, edges = vectors[:, 4], vectors[:, 5], maps[:, 0], maps[:, 1]
    count, rank, flag = whole[:, 0], whole[:, 1], whole[:, 2]
    tolerance, margin = scalars[:, 0], scalars[:, 1]
    N, n = M.shape[0], M.shape[1]
    L = np.empty((n, n))
    work = np.empty(n)
    A = np.empty((3, n))
    V = np.empty((3, 3))
    lengths = np.empty(n)
    U = np.empty((3, 3))
    JMinv = np.empty((3, n))
    half, mid = np.empty(n), np.empty(n)
    per_state = tau_min.shape[0] > 1  # limits (and friction) of each state, or one row for all
    other = 0
    for i in range(N):
        row = i if per_state else 0
        for a in range(n):  # halves first: tau_max - tau_min overflows near the largest float
            half[a] = 0.5 * tau_max[row, a] - 0.5 * tau_min[row, a]
            mid[a] = 0.5 * tau_min[row, a] + 0.5 * tau_max[row, a]
        code = _cholesky(M[i], L, condition_rtol)
        if code:
            flag[i] = code
            other += 1
            continue
        _map_rows(L, J[i], work, JMinv)
        for r in range(3):
            cq = gq = fq = mq = 0.0
            for a in range(n):
                w = JMinv[r, a]
                cq += w * C[i, a]
                gq += w * G[i, a]
                fq += w * friction[i if has_friction else 0, a]
                mq += w * mid[a]
                gens[i, r, a] = w * half[a]
            x_vel[i, r] = jdq[i, r] - cq
            x_grav[i, r] = -gq
            x_fric[i, r] = -fq if has_friction else 0.0
            x_bias[i, r] = x_vel[i, r] + x_grav[i, r] + x_fric[i, r]
            center[i, r] = x_bias[i, r] + mq
        if not _in_range(gens[i], center[i], limit):
            flag[i] = 3
            other += 1
            continue
        A[:, :] = gens[i]
        _left_singular3(A, V, U, s[i])
        if not s[i, 2] > rank_rtol * s[i, 0]:
            flag[i] = 4
            other += 1
            continue
        _principal_axes3(U, axes[i])
        code, slack, tol = _facets3(
            gens[i], center[i], edges[i], lengths, normals[i], offsets[i], rank_rtol, angle_tol
        )
        if code or not slack > tol:
            flag[i] = code if code else 7
            other += 1
            continue
        count[i], rank[i], generic[i] = n * (n - 1), 3, True
        tolerance[i], margin[i] = tol, slack
    return other


def _tolerances() -> tuple[float, float, float, float]:
    """``RANK_RTOL, CONDITION_RTOL, ACCELERATION_RANGE, ANGLE_TOL``, as their modules hold them."""
    return (
        float(_linalg.RANK_RTOL),
        float(_validation.CONDITION_RTOL),
        float(capability.ACCELERATION_RANGE),
        float(_generators.ANGLE_TOL),
    )


def _plain(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """``a`` as a writable C-contiguous float64 array (a copy only if it is not one).

    The compiled loop is specialized for such arrays once; a read-only or strided
    argument would compile (and cache) another specialization for seconds.
    """
    flags = a.flags
    if flags.c_contiguous and flags.writeable and a.dtype == np.float64:
        return a
    return np.array(a, dtype=np.float64, order="C")


def _frozen(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """``a`` as a read-only C-contiguous float64 array: a robot's own limits as they are
    (read-only already), anything else through a read-only view (or copy)."""
    flags = a.flags
    if flags.c_contiguous and not flags.writeable and a.dtype == np.float64:
        return a
    frozen = np.ascontiguousarray(a, dtype=np.float64).view()
    frozen.flags.writeable = False
    return frozen


@functools.lru_cache(maxsize=16)
def _no_friction(n: int) -> NDArray[np.float64]:
    """One row of n zeros: the friction of ideal actuators (the loop only reads it)."""
    return np.zeros((1, n))


class Generic:
    """What :func:`evaluate_generic` computed for a stack.

    Rows with ``flag != 0`` (:data:`FLAGS`) are void; ``other`` counts them.
    ``axes`` and ``radii`` are the ellipsoid's (:func:`dynmanip.ellipsoid.principal_axes`);
    ``count``, ``rank``, ``generic``, ``tolerance`` and ``edges`` (the canonically
    oriented generators) those of each polytope (:class:`~dynmanip.zonotope.ZonotopeBatch`).
    The arrays are views of a few blocks, so that the loop takes few arguments (each
    costs its unboxing on every call, which is most of the cost of one state).
    """

    __slots__ = (
        "x_vel", "x_grav", "x_fric", "x_bias", "center", "radii", "generators", "edges",
        "axes", "normals", "offsets", "count", "rank", "flag", "generic", "tolerance", "margin",
        "other", "_blocks",
    )  # fmt: skip

    def __init__(self, N: int, n: int) -> None:
        F = max_facet_count(3, n)  # the width of every facet array of a 3-D stack
        vectors, maps = np.empty((N, 6, 3)), np.empty((N, 2, 3, n))
        normals, offsets = np.empty((N, F, 3)), np.empty((N, F))
        if F > n * (n - 1):  # few generators: room for a degenerate polytope's facets
            normals[:, n * (n - 1) :] = np.nan
            offsets[:, n * (n - 1) :] = np.nan
        whole, scalars = np.zeros((N, 3), dtype=np.int64), np.empty((N, 2))
        self.axes, self.generic = np.empty((N, 3, 3)), np.empty(N, dtype=np.bool_)
        self.normals, self.offsets = normals, offsets
        self.x_vel, self.x_grav, self.x_fric = vectors[:, 0], vectors[:, 1], vectors[:, 2]
        self.x_bias, self.center, self.radii = vectors[:, 3], vectors[:, 4], vectors[:, 5]
        self.generators, self.edges = maps[:, 0], maps[:, 1]
        self.count, self.rank, self.flag = whole[:, 0], whole[:, 1], whole[:, 2]
        self.tolerance, self.margin = scalars[:, 0], scalars[:, 1]
        self._blocks = (vectors, maps, self.axes, normals, offsets, whole, self.generic, scalars)
        self.other = 0


def evaluate_generic(
    M: NDArray[np.float64],
    J: NDArray[np.float64],
    C: NDArray[np.float64],
    G: NDArray[np.float64],
    jdot_qdot: NDArray[np.float64],
    tau_min: NDArray[np.float64],
    tau_max: NDArray[np.float64],
    tau_friction: NDArray[np.float64] | None = None,
    *,
    plain: bool = False,
) -> Generic:
    """The capability analysis of the generic states of a 3-D task stack.

    Parameters
    ----------
    M : (N, n, n) ndarray
    J : (N, 3, n) ndarray
    C, G : (N, n) ndarray
    jdot_qdot : (N, 3) ndarray
        Shape-checked float64 terms (any values: the flags say which states
        are computed).
    tau_min, tau_max : (n,) or (N, n) ndarray
        Validated torque limits.
    tau_friction : (N, n) ndarray, optional
    plain : bool, default False
        True promises writable C-ordered float64 terms (a ``Robot``'s own), which
        are then passed to the loop without the check of :func:`_plain`.

    Returns
    -------
    Generic
        Arrays per state; ``flag`` (:data:`FLAGS`) is 0 where the row is valid.
    """
    N, n = M.shape[0], M.shape[-1]
    out = Generic(N, n)
    if tau_min.ndim == 1 and tau_max.ndim == 2 or tau_min.ndim == 2 and tau_max.ndim == 1:
        tau_min, tau_max = np.broadcast_arrays(tau_min, tau_max)  # one per state, both
    has_friction = tau_friction is not None
    out.other = _evaluate(
        *((M, J, C, G, jdot_qdot) if plain else [_plain(a) for a in (M, J, C, G, jdot_qdot)]),
        _frozen(tau_min.reshape(-1, n)), _frozen(tau_max.reshape(-1, n)),
        _plain(tau_friction) if has_friction else _no_friction(n), has_friction,
        *out._blocks, _tolerances(),
    )  # fmt: skip
    return out
