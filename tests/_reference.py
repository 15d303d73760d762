"""Independent reference implementations used by the test suite.

Nothing in this module imports :mod:`dynmanip` or pinocchio: the point is to
have a second, deliberately different route to every quantity the library
computes, so that the two can be compared in tests.

Contents
--------
PlanarChainLagrangian
    Equations of motion of a planar chain of uniform rods, derived
    symbolically with sympy from the Lagrangian ``T - V`` and lambdified.
brute_force_zonotope
    Convex hull of all ``2**n`` corners of the box mapped through ``A``.
corner_hull, assert_same_facets
    The hull of given points in any dimension (facets merged by plane, extreme
    points), and the comparison of a polytope's facets with it as sets.
lp_radius
    Largest origin-centred ball inside a zonotope (hull facets + LP check).
lp_directional
    Largest ``t`` with ``t * d`` inside a zonotope (one LP).
lp_nearest_point, lp_distance
    Euclidean projection onto / distance to a zonotope by exact active-set
    enumeration of the box-constrained least-squares problem (not BVLS).

Conventions
-----------
A zonotope here is ``Z = {A @ tau + center : lo <= tau <= hi}`` with ``A`` of
shape ``(m, n)``, ``m`` in ``{2, 3}``, and default box ``[-1, 1]**n``.
"""

from __future__ import annotations

import functools
import itertools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import sympy as sp
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import linprog, minimize
from scipy.spatial import ConvexHull, QhullError

__all__ = [
    "PlanarChainLagrangian",
    "SymbolicChain",
    "derive_planar_chain",
    "brute_force_zonotope",
    "lp_radius",
    "lp_directional",
    "lp_nearest_point",
    "lp_distance",
    "zonotope_contains",
]

FloatArray = NDArray[np.float64]


# ---------------------------------------------------------------------------
# Symbolic Lagrangian dynamics of a planar chain
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class SymbolicChain:
    """Symbolic equations of motion of a planar chain with symbolic parameters.

    All expressions depend on the joint positions ``q``, velocities ``qd``,
    link lengths ``lengths``, link masses ``masses``, payload mass ``mp`` (identically
    zero when the chain was derived without payload) and gravity ``g``.

    Attributes
    ----------
    n : int
        Number of joints.
    has_payload : bool
        Whether a tip point mass is part of the model.
    q, qd, lengths, masses : tuple of sympy.Symbol
        Joint positions, joint velocities, link lengths, link masses.
    mp, g : sympy.Expr
        Payload mass symbol (or ``0``) and gravity symbol.
    T, V : sympy.Expr
        Kinetic and potential energy.
    M : sympy.Matrix
        ``(n, n)`` joint-space inertia, Hessian of ``T`` w.r.t. ``qd``.
    C : sympy.Matrix
        ``(n, 1)`` Coriolis/centrifugal vector from Euler--Lagrange.
    G : sympy.Matrix
        ``(n, 1)`` gravity vector ``dV/dq``.
    tip : sympy.Matrix
        ``(2, 1)`` tip position.
    J : sympy.Matrix
        ``(2, n)`` tip translational Jacobian.
    Jdqd : sympy.Matrix
        ``(2, 1)`` drift term ``sum_ij d2x/dq_i dq_j qd_i qd_j``.
    funcs : dict of str to callable
        Lambdified versions; each has signature
        ``f(q, qd, lengths, masses, mp, g)`` with sequences for the first four.
    """

    n: int
    has_payload: bool
    q: tuple[sp.Symbol, ...]
    qd: tuple[sp.Symbol, ...]
    lengths: tuple[sp.Symbol, ...]
    masses: tuple[sp.Symbol, ...]
    mp: sp.Expr
    g: sp.Symbol
    T: sp.Expr
    V: sp.Expr
    M: sp.Matrix
    C: sp.Matrix
    G: sp.Matrix
    tip: sp.Matrix
    J: sp.Matrix
    Jdqd: sp.Matrix
    funcs: dict[str, Callable[..., object]]


@functools.cache
def derive_planar_chain(n: int, has_payload: bool) -> SymbolicChain:
    """Derive (and cache) the symbolic dynamics of an ``n``-link planar chain.

    The derivation is purely Lagrangian: the kinetic energy ``T`` of every
    uniform rod (translational energy of its centre of mass plus rotational
    energy ``I omega**2 / 2`` with ``I = m l**2 / 12``) and of the optional
    tip point mass is written down explicitly, ``V = sum m g y``, and

    ``d/dt dT/dqd_i - dT/dq_i + dV/dq_i = tau_i``

    is expanded with the chain rule into ``M qdd + C + G``:

    * ``M_ij = d2T / dqd_i dqd_j`` (exact, ``T`` is quadratic in ``qd``),
    * ``C_i = sum_j d2T / dqd_i dq_j * qd_j - dT/dq_i``,
    * ``G_i = dV/dq_i``.

    No ``simplify``/``trigsimp`` is applied (too slow for ``n >= 3``); the
    raw expressions are lambdified with common-subexpression elimination.

    Parameters
    ----------
    n : int
        Number of links/joints, ``n >= 1``.
    has_payload : bool
        Include a point mass ``mp`` at the tip of the last link.

    Returns
    -------
    SymbolicChain
        Symbolic expressions and their lambdified numeric versions.
    """
    if n < 1:
        raise ValueError("n must be >= 1")
    q = sp.symbols(f"q1:{n + 1}", real=True)
    qd = sp.symbols(f"qd1:{n + 1}", real=True)
    ls = sp.symbols(f"l1:{n + 1}", positive=True)
    ms = sp.symbols(f"m1:{n + 1}", positive=True)
    g = sp.Symbol("g", real=True)
    mp: sp.Expr = sp.Symbol("mp", nonnegative=True) if has_payload else sp.Integer(0)

    qv = sp.Matrix(q)
    qdv = sp.Matrix(qd)

    T = sp.Integer(0)
    V = sp.Integer(0)
    joint = sp.Matrix([0, 0])  # base of the current link
    theta = sp.Integer(0)  # absolute angle of the current link
    omega = sp.Integer(0)  # absolute angular velocity of the current link
    for i in range(n):
        theta = theta + q[i]
        omega = omega + qd[i]
        u = sp.Matrix([sp.cos(theta), sp.sin(theta)])
        com = joint + ls[i] / 2 * u
        v_com = com.jacobian(qv) * qdv
        inertia = ms[i] * ls[i] ** 2 / 12
        T += ms[i] * (v_com.T * v_com)[0, 0] / 2 + inertia * omega**2 / 2
        V += ms[i] * g * com[1]
        joint = joint + ls[i] * u
    tip = joint
    J = tip.jacobian(qv)
    if has_payload:
        v_tip = J * qdv
        T += mp * (v_tip.T * v_tip)[0, 0] / 2
        V += mp * g * tip[1]

    dT_dqd = sp.Matrix([sp.diff(T, s) for s in qd])
    M = dT_dqd.jacobian(qdv)
    dT_dq = sp.Matrix([sp.diff(T, s) for s in q])
    C = dT_dqd.jacobian(qv) * qdv - dT_dq
    G = sp.Matrix([sp.diff(V, s) for s in q])
    Jdqd = sp.Matrix(
        [
            sum(sp.diff(tip[k], q[i], q[j]) * qd[i] * qd[j] for i in range(n) for j in range(n))
            for k in range(2)
        ]
    )

    args = [list(q), list(qd), list(ls), list(ms), mp if has_payload else sp.Symbol("_mp"), g]

    def lam(expr: sp.Expr | sp.Matrix) -> Callable[..., object]:
        return sp.lambdify(args, expr, modules="numpy", cse=True)

    funcs = {
        "T": lam(T),
        "V": lam(V),
        "M": lam(M),
        "C": lam(C),
        "G": lam(G),
        "tip": lam(tip),
        "J": lam(J),
        "Jdqd": lam(Jdqd),
    }
    return SymbolicChain(
        n=n,
        has_payload=has_payload,
        q=tuple(q),
        qd=tuple(qd),
        lengths=tuple(ls),
        masses=tuple(ms),
        mp=mp,
        g=g,
        T=T,
        V=V,
        M=M,
        C=C,
        G=G,
        tip=tip,
        J=J,
        Jdqd=Jdqd,
        funcs=funcs,
    )


class PlanarChainLagrangian:
    """Planar serial chain of uniform rods, dynamics from a sympy Lagrangian.

    All joints are revolute about +z; the arm moves in the x-y plane and
    gravity acts along -y. Joint angles are relative: link ``i`` has absolute
    angle ``q_1 + ... + q_i`` measured from +x. Link ``i`` is a uniform rod of
    length ``l_i`` and mass ``m_i`` (COM at its midpoint, inertia
    ``m_i l_i**2 / 12`` about the COM). An optional point mass ``payload``
    sits at the tip of the last link. Potential energy is ``sum m g y`` (zero
    at ``y = 0``).

    The symbolic derivation is shared between instances with the same
    ``(n, payload > 0)``; link parameters enter as lambdify arguments.

    Parameters
    ----------
    lengths : array_like, shape (n,)
        Link lengths (positive).
    masses : array_like, shape (n,)
        Link masses (positive).
    payload : float, optional
        Tip point mass, default ``0.0`` (no payload).
    gravity : float, optional
        Gravity magnitude along -y, default ``9.81``.

    Notes
    -----
    Every numeric method returns the joint-space equation
    ``tau = M(q) qdd + C(q, qd) + G(q)``.
    """

    def __init__(
        self,
        lengths: ArrayLike,
        masses: ArrayLike,
        payload: float = 0.0,
        gravity: float = 9.81,
    ) -> None:
        self.lengths = np.asarray(lengths, dtype=float).reshape(-1)
        self.masses = np.asarray(masses, dtype=float).reshape(-1)
        if self.lengths.shape != self.masses.shape or self.lengths.size == 0:
            raise ValueError("lengths and masses must be non-empty and of equal length")
        if payload < 0:
            raise ValueError("payload must be non-negative")
        self.n = int(self.lengths.size)
        self.payload = float(payload)
        self.g = float(gravity)
        self.symbolic = derive_planar_chain(self.n, self.payload > 0.0)

    # -- helpers -----------------------------------------------------------

    def _vec(self, x: ArrayLike, name: str) -> FloatArray:
        a = np.asarray(x, dtype=float).reshape(-1)
        if a.shape != (self.n,):
            raise ValueError(f"{name} must have shape ({self.n},), got {a.shape}")
        return a

    def _call(self, key: str, q: ArrayLike, qd: ArrayLike | None = None) -> FloatArray:
        qa = self._vec(q, "q")
        qda = np.zeros(self.n) if qd is None else self._vec(qd, "qd")
        out = self.symbolic.funcs[key](
            list(qa), list(qda), list(self.lengths), list(self.masses), self.payload, self.g
        )
        return np.asarray(out, dtype=float)

    # -- dynamics ----------------------------------------------------------

    def mass_matrix(self, q: ArrayLike) -> FloatArray:
        """Joint-space inertia matrix ``M(q)``, shape ``(n, n)``."""
        return self._call("M", q).reshape(self.n, self.n)

    def coriolis(self, q: ArrayLike, qd: ArrayLike) -> FloatArray:
        """Coriolis/centrifugal torque vector ``C(q, qd)``, shape ``(n,)``."""
        return self._call("C", q, qd).reshape(self.n)

    def gravity(self, q: ArrayLike) -> FloatArray:
        """Gravity torque vector ``G(q) = dV/dq``, shape ``(n,)``."""
        return self._call("G", q).reshape(self.n)

    def inverse_dynamics(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> FloatArray:
        """Joint torques ``M qdd + C + G``, shape ``(n,)``."""
        return self.mass_matrix(q) @ self._vec(qdd, "qdd") + self.coriolis(q, qd) + self.gravity(q)

    # -- kinematics --------------------------------------------------------

    def position(self, q: ArrayLike) -> FloatArray:
        """Tip position ``(x, y)``, shape ``(2,)``."""
        return self._call("tip", q).reshape(2)

    def jacobian(self, q: ArrayLike) -> FloatArray:
        """Tip translational Jacobian ``dx/dq``, shape ``(2, n)``."""
        return self._call("J", q).reshape(2, self.n)

    def jdot_qdot(self, q: ArrayLike, qd: ArrayLike) -> FloatArray:
        """Drift ``Jdot(q, qd) qd``, the tip acceleration at ``qdd = 0``, shape ``(2,)``."""
        return self._call("Jdqd", q, qd).reshape(2)

    # -- energies ----------------------------------------------------------

    def kinetic_energy(self, q: ArrayLike, qd: ArrayLike) -> float:
        """Kinetic energy ``T(q, qd)``."""
        return float(self._call("T", q, qd))

    def potential_energy(self, q: ArrayLike) -> float:
        """Potential energy ``V(q) = sum m g y`` over link COMs and payload."""
        return float(self._call("V", q))

    def total_energy(self, q: ArrayLike, qd: ArrayLike) -> float:
        """Total mechanical energy ``T + V``."""
        return self.kinetic_energy(q, qd) + self.potential_energy(q)


# ---------------------------------------------------------------------------
# Zonotope references
# ---------------------------------------------------------------------------


def _box(n: int, lo: ArrayLike | None, hi: ArrayLike | None) -> tuple[FloatArray, FloatArray]:
    lo_a = -np.ones(n) if lo is None else np.broadcast_to(np.asarray(lo, float), (n,)).copy()
    hi_a = np.ones(n) if hi is None else np.broadcast_to(np.asarray(hi, float), (n,)).copy()
    if np.any(hi_a < lo_a):
        raise ValueError("need lo <= hi")
    return lo_a, hi_a


def _prep(A: ArrayLike, center: ArrayLike | None) -> tuple[FloatArray, FloatArray]:
    A_a = np.atleast_2d(np.asarray(A, dtype=float))
    m = A_a.shape[0]
    c = np.zeros(m) if center is None else np.asarray(center, dtype=float).reshape(-1)
    if c.shape != (m,):
        raise ValueError(f"center must have shape ({m},), got {c.shape}")
    return A_a, c


def _scale(A: FloatArray, c: FloatArray, lo: FloatArray, hi: FloatArray) -> float:
    """A length scale of the problem, for relative tolerances."""
    half = 0.5 * (hi - lo)
    return float(1.0 + np.linalg.norm(c) + np.sum(np.linalg.norm(A, axis=0) * half))


def brute_force_zonotope(
    A: ArrayLike,
    center: ArrayLike | None = None,
    *,
    lo: ArrayLike | None = None,
    hi: ArrayLike | None = None,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """H- and V-representation of a zonotope from all ``2**n`` box corners.

    Parameters
    ----------
    A : array_like, shape (m, n)
        Generator matrix, ``m`` in ``{2, 3}``, rank ``m``.
    center : array_like, shape (m,), optional
        Offset; default zero.
    lo, hi : array_like or float, optional
        Box bounds on ``tau`` (default ``-1`` and ``1``).

    Returns
    -------
    vertices : ndarray, shape (k, m)
        Extreme points of the zonotope; counter-clockwise for ``m == 2``.
        Corners lying on an edge/facet without being extreme are dropped.
    normals : ndarray, shape (f, m)
        Unit outward facet normals, one row per facet plane (triangulated
        coplanar facets of the 3-D hull are merged).
    offsets : ndarray, shape (f,)
        ``d`` such that the zonotope is ``{x : normals @ x <= offsets}``.

    Raises
    ------
    ValueError
        If the zonotope is not full-dimensional.
    """
    A_a, c = _prep(A, center)
    m, n = A_a.shape
    if m not in (2, 3):
        raise ValueError("only m = 2 or 3 supported")
    lo_a, hi_a = _box(n, lo, hi)
    if np.linalg.matrix_rank(A_a[:, hi_a > lo_a]) < m:
        raise ValueError("zonotope is not full-dimensional")
    corners = np.array(list(itertools.product(*zip(lo_a, hi_a, strict=True))), dtype=float)
    pts = corners @ A_a.T + c
    try:
        hull = ConvexHull(pts)
    except QhullError as exc:  # pragma: no cover - guarded by the rank check
        raise ValueError("degenerate zonotope") from exc

    scale = _scale(A_a, c, lo_a, hi_a)
    tol = 1e-9 * scale
    normals_raw = hull.equations[:, :m]
    offsets_raw = -hull.equations[:, m]
    # Qhull normals are unit already; renormalise defensively.
    nrm = np.linalg.norm(normals_raw, axis=1)
    normals_raw = normals_raw / nrm[:, None]
    offsets_raw = offsets_raw / nrm
    normals: list[FloatArray] = []
    offsets: list[float] = []
    for nv, dv in zip(normals_raw, offsets_raw, strict=True):
        if any(
            np.linalg.norm(nv - nu) < 1e-9 and abs(dv - du) < tol
            for nu, du in zip(normals, offsets, strict=True)
        ):
            continue
        normals.append(nv)
        offsets.append(float(dv))
    N = np.array(normals)
    d = np.array(offsets)

    # Keep only genuine extreme points: the active facet normals must span R^m.
    verts = []
    for idx in hull.vertices:  # counter-clockwise in 2-D
        p = pts[idx]
        active = np.abs(N @ p - d) <= tol
        if np.linalg.matrix_rank(N[active], tol=1e-7) == m:
            verts.append(p)
    return np.array(verts), N, d


def corner_hull(P: ArrayLike, tol: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Facets (merged by plane) and extreme points of the hull of the points ``P (p, d)``, any d.

    Returns ``(N, d, V)``: unit normals, offsets (the hull is ``{x : N x <= d}``) and
    the extreme points, with ``tol`` the absolute tolerance of offsets and points.
    """
    P = np.asarray(P, dtype=float)
    hull = ConvexHull(P)
    E = hull.equations / np.linalg.norm(hull.equations[:, :-1], axis=1)[:, None]
    # Triangulated facets of one plane agree to round-off: group them on a coarse grid, then
    # merge the few groups a grid line split.
    E = np.unique(np.round(E / [*[1e-6] * P.shape[1], 1e-6 + tol]), axis=0, return_index=True)[1]
    E = hull.equations[E] / np.linalg.norm(hull.equations[E, :-1], axis=1)[:, None]
    keep = []
    for j, e in enumerate(E):
        if not any(
            np.abs(E[i, :-1] - e[:-1]).max() < 1e-7 and abs(E[i, -1] - e[-1]) < tol for i in keep
        ):
            keep.append(j)
    N, d = E[keep, :-1], -E[keep, -1]
    candidates = P[hull.vertices]
    active = np.abs(N @ candidates.T - d[:, None]) <= tol  # (facets, candidates)
    verts = []
    for p, on in zip(candidates, active.T):
        if np.linalg.matrix_rank(N[on], tol=1e-7) == P.shape[1]:
            if not any(np.abs(p - v).max() <= tol for v in verts):
                verts.append(p)
    return N, d, np.array(verts)


def assert_same_facets(normals, offsets, N, d, tol: float, *, normal_tol: float = 1e-7) -> None:
    """Our facets and the reference's are the same set of (unit normal, offset)."""
    assert len(normals) == len(N), f"{len(normals)} facets, the hull has {len(N)}"
    for n, off in zip(normals, offsets):
        j = int(np.argmin(np.abs(N - n).max(axis=1)))
        assert np.abs(N[j] - n).max() < normal_tol, "a facet normal of ours is not the hull's"
        assert abs(d[j] - off) <= tol
    # no two of ours are the same plane (so the counts compare sets)
    gaps = np.abs(normals[:, None] - normals[None]).max(axis=2) + np.eye(len(normals))
    assert gaps.min() > normal_tol


def zonotope_contains(
    A: ArrayLike,
    center: ArrayLike | None,
    point: ArrayLike,
    *,
    lo: ArrayLike | None = None,
    hi: ArrayLike | None = None,
) -> bool:
    """LP feasibility test: is ``point`` in ``{A tau + center : lo <= tau <= hi}``?

    Parameters
    ----------
    A : array_like, shape (m, n)
        Generator matrix.
    center : array_like, shape (m,) or None
        Offset; ``None`` means zero.
    point : array_like, shape (m,)
        Query point.
    lo, hi : array_like or float, optional
        Box bounds (default ``-1`` and ``1``).

    Returns
    -------
    bool
        ``True`` iff HiGHS finds a feasible ``tau``.
    """
    A_a, c = _prep(A, center)
    n = A_a.shape[1]
    lo_a, hi_a = _box(n, lo, hi)
    p = np.asarray(point, dtype=float).reshape(-1)
    res = linprog(
        np.zeros(n),
        A_eq=A_a,
        b_eq=p - c,
        bounds=list(zip(lo_a, hi_a, strict=True)),
        method="highs",
    )
    if res.status not in (0, 2):
        raise RuntimeError(f"linprog failed: {res.message}")
    return bool(res.status == 0)


def lp_radius(
    A: ArrayLike,
    center: ArrayLike | None = None,
    *,
    lo: ArrayLike | None = None,
    hi: ArrayLike | None = None,
) -> float:
    """Radius of the largest ball about the origin contained in the zonotope.

    ``r = max(0, min_i d_i)`` from the brute-force hull facets; membership of
    the origin is verified independently with an LP feasibility problem
    ``A tau = -center, lo <= tau <= hi``.

    Parameters
    ----------
    A : array_like, shape (m, n)
        Generator matrix (full row rank).
    center : array_like, shape (m,), optional
        Offset; default zero.
    lo, hi : array_like or float, optional
        Box bounds (default ``-1`` and ``1``).

    Returns
    -------
    float
        The radius (``0.0`` if the origin is outside or on the boundary).

    Raises
    ------
    AssertionError
        If the hull and the LP disagree about membership of the origin by more
        than a tolerance.
    """
    A_a, c = _prep(A, center)
    lo_a, hi_a = _box(A_a.shape[1], lo, hi)
    _, _, d = brute_force_zonotope(A_a, c, lo=lo_a, hi=hi_a)
    dmin = float(np.min(d))
    tol = 1e-8 * _scale(A_a, c, lo_a, hi_a)
    inside_lp = zonotope_contains(A_a, c, np.zeros(A_a.shape[0]), lo=lo_a, hi=hi_a)
    if dmin > tol and not inside_lp:
        raise AssertionError(f"hull says origin inside (min d={dmin}) but LP infeasible")
    if dmin < -tol and inside_lp:
        raise AssertionError(f"hull says origin outside (min d={dmin}) but LP feasible")
    return max(0.0, dmin)


def lp_directional(
    A: ArrayLike,
    center: ArrayLike | None,
    direction: ArrayLike,
    *,
    lo: ArrayLike | None = None,
    hi: ArrayLike | None = None,
) -> float | None:
    """Largest ``t`` with ``t * direction / |direction|`` inside the zonotope.

    Solves ``max t  s.t.  A tau + center = t d,  lo <= tau <= hi`` over
    ``(t, tau)`` with HiGHS.

    Parameters
    ----------
    A : array_like, shape (m, n)
        Generator matrix.
    center : array_like, shape (m,) or None
        Offset; ``None`` means zero.
    direction : array_like, shape (m,)
        Non-zero direction (normalised internally).
    lo, hi : array_like or float, optional
        Box bounds (default ``-1`` and ``1``).

    Returns
    -------
    float or None
        ``t`` (may be negative if the zonotope lies behind the origin along
        ``d``), or ``None`` if the line ``{t d}`` misses the zonotope.
    """
    A_a, c = _prep(A, center)
    m, n = A_a.shape
    lo_a, hi_a = _box(n, lo, hi)
    dvec = np.asarray(direction, dtype=float).reshape(-1)
    norm = np.linalg.norm(dvec)
    if dvec.shape != (m,) or norm == 0.0:
        raise ValueError("direction must be a non-zero vector of shape (m,)")
    dvec = dvec / norm
    cost = np.zeros(n + 1)
    cost[0] = -1.0
    A_eq = np.hstack([-dvec[:, None], A_a])
    bounds = [(None, None)] + list(zip(lo_a, hi_a, strict=True))
    res = linprog(cost, A_eq=A_eq, b_eq=-c, bounds=bounds, method="highs")
    if res.status == 2:
        return None
    if res.status != 0:
        raise RuntimeError(f"linprog failed: {res.message}")
    return float(res.x[0])


def _lsq_active_set_enumeration(
    A: FloatArray, b: FloatArray, lo: FloatArray, hi: FloatArray
) -> FloatArray:
    """Exact ``argmin |A tau - b|`` over the box by enumerating ``3**n`` active sets.

    For every assignment of each coordinate to ``lo``, ``hi`` or *free*, the
    free coordinates are solved by unconstrained least squares; feasible
    candidates are compared. Because the problem is convex, some optimum has
    linearly independent free columns (move along null directions until a
    bound becomes active), and for that active set the least-squares solution
    is unique and equals the optimum, so the enumeration is exact.
    """
    n = A.shape[1]
    best: FloatArray | None = None
    best_val = np.inf
    tol = 1e-12 * (1.0 + np.max(np.abs(hi - lo)))
    for assign in itertools.product((0, 1, 2), repeat=n):
        a = np.array(assign)
        tau = np.where(a == 0, lo, hi).astype(float)
        free = a == 2
        if np.any(free):
            rhs = b - A[:, ~free] @ tau[~free]
            sol, *_ = np.linalg.lstsq(A[:, free], rhs, rcond=None)
            if np.any(sol < lo[free] - tol) or np.any(sol > hi[free] + tol):
                continue
            tau[free] = np.clip(sol, lo[free], hi[free])
        val = float(np.sum((A @ tau - b) ** 2))
        if val < best_val:
            best_val = val
            best = tau
    assert best is not None  # the all-at-lo vertex is always feasible
    return best


def lp_nearest_point(
    A: ArrayLike,
    center: ArrayLike | None,
    point: ArrayLike,
    *,
    lo: ArrayLike | None = None,
    hi: ArrayLike | None = None,
    max_enumeration: int = 9,
) -> tuple[float, FloatArray]:
    """Euclidean projection of ``point`` onto the zonotope.

    Solves ``min |A tau + center - point|`` over ``lo <= tau <= hi`` by exact
    active-set enumeration (``3**n`` small least-squares solves) when
    ``n <= max_enumeration``; otherwise by L-BFGS-B with tight tolerances
    (less accurate, roughly ``1e-8`` relative).

    Parameters
    ----------
    A : array_like, shape (m, n)
        Generator matrix.
    center : array_like, shape (m,) or None
        Offset; ``None`` means zero.
    point : array_like, shape (m,)
        Query point.
    lo, hi : array_like or float, optional
        Box bounds (default ``-1`` and ``1``).
    max_enumeration : int, optional
        Largest ``n`` for which the exact enumeration is used.

    Returns
    -------
    distance : float
        ``0.0`` if the point is inside (LP feasibility check), else the
        Euclidean distance.
    nearest : ndarray, shape (m,)
        The nearest point of the zonotope (``point`` itself if inside).
    """
    A_a, c = _prep(A, center)
    n = A_a.shape[1]
    lo_a, hi_a = _box(n, lo, hi)
    p = np.asarray(point, dtype=float).reshape(-1)
    if zonotope_contains(A_a, c, p, lo=lo_a, hi=hi_a):
        return 0.0, p.copy()
    b = p - c
    if n <= max_enumeration:
        tau = _lsq_active_set_enumeration(A_a, b, lo_a, hi_a)
    else:
        res = minimize(
            lambda t: 0.5 * float(np.sum((A_a @ t - b) ** 2)),
            x0=0.5 * (lo_a + hi_a),
            jac=lambda t: A_a.T @ (A_a @ t - b),
            bounds=list(zip(lo_a, hi_a, strict=True)),
            method="L-BFGS-B",
            options={"ftol": 1e-15, "gtol": 1e-13, "maxiter": 10_000},
        )
        tau = res.x
    nearest = A_a @ tau + c
    return float(np.linalg.norm(p - nearest)), nearest


def lp_distance(
    A: ArrayLike,
    center: ArrayLike | None,
    point: ArrayLike,
    *,
    lo: ArrayLike | None = None,
    hi: ArrayLike | None = None,
) -> float:
    """Euclidean distance from ``point`` to the zonotope (``0.0`` if inside).

    See :func:`lp_nearest_point` for the method (box-constrained least squares
    by exact active-set enumeration, not BVLS).
    """
    return lp_nearest_point(A, center, point, lo=lo, hi=hi)[0]
