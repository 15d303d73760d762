"""The capability kernel: from the dynamics terms of N states to every measure.

One function, :func:`evaluate`, for a stack of states; :func:`~dynmanip.analyze`
runs it on a stack of one and :func:`~dynmanip.analyze_batch` on chunks of
thousands.  The steps, each a call into the module that owns the formula:

1. :func:`dynmanip.dynamics.check_terms` and
   :func:`dynmanip._validation.check_mass_matrix` -- finite terms of
   matching shapes, symmetric positive definite M;
2. :func:`dynmanip.dynamics.acceleration_map` -- one batched solve for
   ``J M^-1``; then ``x_vel`` (Eq. 6), ``x_grav`` (Eq. 7) and, with friction,
   ``x_fric = -J M^-1 tau_f`` (:mod:`dynmanip.actuators`);
3. :func:`dynmanip.capability.polytope_generators` -- ``J M^-1 L`` and the
   centre of the polytope (Eq. 12), with limits the same at every state or
   per state (motor torque-speed lines);
4. one batched SVD of ``J M^-1 L`` -- the rank of every polytope and the
   weighted dynamic manipulability ellipsoids (Eqs. 13-17), through
   :func:`dynmanip.ellipsoid.principal_axes`;
5. :func:`dynmanip.zonotope.zonotope_batch` -- the facets (a state's vertices
   are enumerated when its polytope is first asked for them);
6. :func:`dynmanip.capability.margin_batch` and
   :func:`dynmanip.capability.directional_batch` -- r*, the signed margin and
   the directional capability.
"""

from __future__ import annotations

import functools
import os
import warnings
from types import ModuleType
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from .. import _linalg
from .._records import build
from .._validation import StateError, check_mass_matrix
from ..capability import (
    directional_batch,
    margin_batch,
    polytope_generators,
    range_failure,
)
from ..dynamics import (
    BatchTerms,
    acceleration_map,
    check_term_shapes,
    check_terms,
    gravity_bias_from_map,
    velocity_bias_from_map,
)
from ..ellipsoid import principal_axes
from ..zonotope import ZonotopeBatch, max_facet_count, zonotope_batch

__all__ = [
    "FACET_BUDGET",
    "KERNEL_STATES",
    "Evaluation",
    "COMPILE_AFTER",
    "compiled_kernel",
    "compiled_policy",
    "evaluate",
    "evaluate_general",
    "load_compiled",
    "states_per_call",
]

FACET_BUDGET = 1 << 24
"""Facet values (normals and offsets) one :func:`evaluate` call holds at most: 128 MB.

A 7-joint arm's polytopes have 42 facets, so this is 99 864 states; a 200-joint
chain's have 39 800, so 105 states a call."""


KERNEL_STATES = 1024
"""States per :func:`evaluate` call of the batched analysis (a chunk is cut into such stacks).

A 7-joint arm's per-pair work arrays of 1024 states (about 2 MB each) stay in
a core's cache; at 4096 they do not, and the kernel runs about 10 % slower.
Fewer states than this add numpy's per-call costs back."""


def states_per_call(m: int, n: int) -> int:
    """States per :func:`evaluate` call that keep its facets within :data:`FACET_BUDGET` (>= 1)."""
    return max(1, FACET_BUDGET // (max_facet_count(m, n) * (m + 1)))


class Evaluation(NamedTuple):
    """Every measure of the capability analysis at N states (arrays, one row per state).

    Attributes
    ----------
    x_vel, x_grav, x_bias : (N, m) ndarray
        ``x_bias = x_vel + x_grav + x_fric``.
    x_fric : (N, m) ndarray
        Friction bias ``-J M^-1 tau_f`` (zeros without friction).
    polytopes : ZonotopeBatch
        The acceleration polytopes (centre ``x_bias + J M^-1 (tau_min + tau_max) / 2``).
    ellipsoid_axes : (N, m, m) ndarray
    ellipsoid_radii : (N, m) ndarray
        The weighted dynamic manipulability ellipsoids (centred on the polytope centre).
    margin : (N,) ndarray
        Signed margin of zero acceleration (weighted by ``task_scale``; NaN
        where undefined).
    directional : (N,) ndarray or None
        Largest acceleration along the direction; NaN where the line misses.
    """

    x_vel: NDArray[np.float64]
    x_grav: NDArray[np.float64]
    x_bias: NDArray[np.float64]
    x_fric: NDArray[np.float64]
    polytopes: ZonotopeBatch
    ellipsoid_axes: NDArray[np.float64]
    ellipsoid_radii: NDArray[np.float64]
    margin: NDArray[np.float64]
    directional: NDArray[np.float64] | None


def evaluate_general(
    terms: BatchTerms,
    tau_min: NDArray[np.float64],
    tau_max: NDArray[np.float64],
    direction: NDArray[np.float64] | None = None,
    *,
    task_scale: NDArray[np.float64] | None = None,
    radius: bool = True,
    tau_friction: NDArray[np.float64] | None = None,
) -> Evaluation:
    """The capability analysis of a stack of states from their dynamics terms, in numpy.

    Every case, degenerate ones included; :func:`evaluate` hands it the states
    the compiled common case does not cover.  Parameters and result as
    :func:`evaluate`.
    """
    check_term_shapes(terms)
    return _general(terms, tau_min, tau_max, direction, task_scale, radius, tau_friction)


def evaluate(
    terms: BatchTerms,
    tau_min: NDArray[np.float64],
    tau_max: NDArray[np.float64],
    direction: NDArray[np.float64] | None = None,
    *,
    task_scale: NDArray[np.float64] | None = None,
    radius: bool = True,
    tau_friction: NDArray[np.float64] | None = None,
    own_terms: bool = False,
) -> Evaluation:
    """The capability analysis of a stack of states from their dynamics terms.

    Parameters
    ----------
    terms : BatchTerms
        N states; checked here.
    tau_min, tau_max : (n,) or (N, n) ndarray
        Validated torque limits, the same at every state or per state.
    direction : (m,) ndarray, optional
        Validated unit direction for the directional capability.
    task_scale : (m,) ndarray, optional
        Validated positive weights: the margin (and r*) are measured on the
        polytope scaled by them, ``{task_scale * a : a in P}``; everything
        else stays in the task's own units.
    radius : bool, default True
        False when the margin is undefined (a mixed-unit task without
        weights): it is NaN.
    tau_friction : (N, n) ndarray, optional
        Friction torques ``tau_f`` the actuators must supply; none by default.
    own_terms : bool, default False
        True promises a :class:`~dynmanip.robot.Robot`'s own terms: consistent
        shapes and writable C-ordered float64 arrays, whose checks are then skipped.

    Returns
    -------
    Evaluation

    Raises
    ------
    StateError
        Naming the first state (of several) with non-finite terms or a mass
        matrix that is not symmetric positive definite.
    """
    if not own_terms:
        check_term_shapes(terms)
    N, m, n = terms.J.shape
    # the compiled case: a 3-D task with Euclidean r* (weighted or undefined r*: numpy)
    common = m == 3 and n >= 3 and N > 0 and radius and task_scale is None
    compiled = compiled_kernel(N) if common else None
    if compiled is None:
        return _general(terms, tau_min, tau_max, direction, task_scale, radius, tau_friction)
    return _generic_first(compiled, terms, tau_min, tau_max, direction, tau_friction, own_terms)


def _general(terms, tau_min, tau_max, direction, task_scale, radius, tau_friction) -> Evaluation:
    try:
        check_mass_matrix(terms.M)
    except ValueError:
        check_terms(terms)  # a non-finite M is named as such
        raise
    # Non-finite or huge terms are diagnosed below, not warned about on the way.
    with np.errstate(invalid="ignore", over="ignore"):
        JMinv = acceleration_map(terms.J, terms.M)
        x_vel = velocity_bias_from_map(JMinv, terms.C, terms.jdot_qdot)
        x_grav = gravity_bias_from_map(JMinv, terms.G)
        x_bias = x_vel + x_grav
        if tau_friction is None:
            x_fric = np.zeros_like(x_bias)
        else:
            x_fric = -(JMinv @ tau_friction[..., None])[..., 0]
            x_bias = x_bias + x_fric
        gens, center = polytope_generators(JMinv, tau_min, tau_max, x_bias)
    failure = range_failure(gens, center, x_vel, x_grav)
    if failure is not None:  # the diagnosis only on failure
        check_terms(terms)  # non-finite terms are named as such
        raise StateError(failure[1], state=failure[0], states=len(gens))
    N = gens.shape[0]
    U, s = _linalg.left_singular(gens)  # an empty stack gives empty factors
    axes, radii = principal_axes(U, s)
    polytopes = zonotope_batch(gens, center, svd=(U, s))  # vertices: lazily, per state
    if not radius:
        margin = np.full(N, np.nan)
    elif task_scale is not None:
        weighted = zonotope_batch(gens * task_scale[:, None], center * task_scale)
        margin = margin_batch(weighted)
    else:
        margin = margin_batch(polytopes)
    directional = _directional(polytopes, direction)
    return Evaluation(
        x_vel=x_vel,
        x_grav=x_grav,
        x_bias=x_bias,
        x_fric=x_fric,
        polytopes=polytopes,
        ellipsoid_axes=axes,
        ellipsoid_radii=radii,
        margin=margin,
        directional=directional,
    )


COMPILE_AFTER = 2048
"""States (of 3-D tasks) a process analyses in numpy before it loads the compiled kernel.

Loading it costs about half a second (numba's start-up and its cached machine code;
compiling it, once per installation, several seconds): more than a thousand states
in numpy.  So one ``dynmanip analyze`` stays as quick as it was, and a loop over
states, a trajectory or a sweep switches after its first 2048 states."""

_POLICIES = {
    **dict.fromkeys(("auto", ""), "auto"),
    **dict.fromkeys(("always", "1", "true", "yes", "on"), "always"),
    **dict.fromkeys(("never", "0", "false", "no", "off"), "never"),
}
_policy: str | None = None  # the compiled-kernel policy of this process, once read
_counted = 0  # 3-D states the numpy kernel has analysed while the policy is "auto"
_chosen: tuple = ()  # (the compiled kernel or None,) once the policy has chosen; replaced whole


def compiled_policy(policy: str | None = None) -> str:
    """The compiled-kernel policy of this process, or set it: ``auto``, ``always`` or ``never``.

    It starts as the environment variable ``DYNMANIP_COMPILED`` says: unset or
    ``auto`` (default) -- load the compiled kernel after :data:`COMPILE_AFTER`
    states; ``1``/``always`` -- from the first state; ``0``/``never`` -- numpy
    only (an unknown value counts as ``auto``, with a warning).  Every policy
    gives the same results to round-off, but for the ellipsoid's axes within a
    repeated radius, where any orthonormal basis is the ellipsoid's.
    """
    global _chosen, _policy
    if policy is not None:
        if policy not in _POLICIES or not policy:
            raise ValueError(
                f"the compiled-kernel policy must be one of auto, always, never; got {policy!r}"
            )
        _policy = _POLICIES[policy]
        _chosen = ()  # chosen again at the next call
    elif _policy is None:
        value = os.environ.get("DYNMANIP_COMPILED", "auto").strip().lower()
        if value not in _POLICIES:
            warnings.warn(
                f"DYNMANIP_COMPILED={value!r} is not auto, always (1) or never (0): using auto",
                RuntimeWarning,
                stacklevel=2,
            )
        _policy = _POLICIES.get(value, "auto")
    return _policy


def compiled_kernel(states: int = 0) -> ModuleType | None:
    """The compiled common case (:mod:`._compiled`) for a call on ``states`` states, or None.

    None -- numpy, :func:`evaluate_general` -- when the policy
    (:func:`compiled_policy`) is ``never``, when it is ``auto`` and this process
    has analysed fewer than :data:`COMPILE_AFTER` states so far (these
    ``states`` included), or when the compiled kernel cannot be loaded.
    """
    global _chosen, _counted
    chosen = _chosen
    if chosen:
        return chosen[0]
    policy = compiled_policy()
    if policy == "never":
        return None
    if policy == "auto":
        _counted += states
        if _counted < COMPILE_AFTER:
            return None
    _chosen = (load_compiled(),)
    return _chosen[0]


@functools.lru_cache(maxsize=1)
def load_compiled() -> ModuleType | None:
    """:mod:`._compiled` (numba imported, its machine code loaded), or None.

    None, with one warning, when numba is missing or cannot set the loop up --
    e.g. it finds no writable place for its cache (a read-only installation
    without a writable home: set ``NUMBA_CACHE_DIR``); numpy then runs every state.
    """
    try:
        from . import _compiled
    except Exception as exc:  # ImportError, or numba's RuntimeError "cannot cache ..."
        warnings.warn(
            f"dynmanip analyses in numpy only: its compiled kernel is unavailable ({exc})",
            RuntimeWarning,
            stacklevel=2,
        )
        return None
    return _compiled


def _generic_first(
    compiled, terms, tau_min, tau_max, direction, tau_friction, own_terms=False
) -> Evaluation:
    """:func:`evaluate` of a 3-D task: the compiled case, the other states in numpy."""
    fast = compiled.evaluate_generic(
        terms.M,
        terms.J,
        terms.C,
        terms.G,
        terms.jdot_qdot,
        tau_min,
        tau_max,
        tau_friction,
        plain=own_terms,
    )
    other = np.flatnonzero(fast.flag) if fast.other else None
    if other is not None and np.logical_or.reduce(fast.flag[other] <= 3):
        # A state the general kernel may refuse: it names the input, by its index in this stack.
        return _general(terms, tau_min, tau_max, direction, None, True, tau_friction)
    polytopes = build(
        ZonotopeBatch,
        center=fast.center,
        generators=fast.generators,
        normals=fast.normals,
        offsets=fast.offsets,
        facet_count=fast.count,
        rank=fast.rank,
        generic=fast.generic,
        tolerance=fast.tolerance,
        vertices=None,
        faces=None,
        edges=fast.edges,
    )
    x = (fast.x_vel, fast.x_grav, fast.x_bias, fast.x_fric)
    axes, radii, margin = fast.axes, fast.radii, fast.margin
    if other is not None:  # degenerate polytopes, or zero acceleration outside: in numpy
        rest = _general(
            terms[other],
            tau_min if tau_min.ndim == 1 else tau_min[other],
            tau_max if tau_max.ndim == 1 else tau_max[other],
            None,
            None,
            True,
            None if tau_friction is None else tau_friction[other],
        )
        for mine, theirs in zip(x, (rest.x_vel, rest.x_grav, rest.x_bias, rest.x_fric)):
            mine[other] = theirs
        axes[other], radii[other], margin[other] = (
            rest.ellipsoid_axes,
            rest.ellipsoid_radii,
            rest.margin,
        )
        for name in _SCATTERED:
            getattr(polytopes, name)[other] = getattr(rest.polytopes, name)
    directional = _directional(polytopes, direction)
    return Evaluation(*x, polytopes, axes, radii, margin, directional)


def _directional(polytopes: ZonotopeBatch, direction) -> NDArray[np.float64] | None:
    """The largest acceleration along ``direction`` for each polytope (None without one)."""
    if direction is None:
        return None
    return directional_batch(polytopes.normals, polytopes.offsets, polytopes.tolerance, direction)


_SCATTERED = (
    "center", "generators", "normals", "offsets", "facet_count", "rank", "generic", "tolerance",
    "edges",
)  # fmt: skip
"""The :class:`ZonotopeBatch` arrays of the states the general kernel computed."""
