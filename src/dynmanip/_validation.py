"""Argument checks: the one home of input validation.

Every public function validates its inputs here, at the boundary, so that the
geometry below can assume finite float64 arrays of the right shape.  Each check
raises :class:`ValueError` naming the argument and what was expected, and
returns the validated value (float64 arrays, Python numbers).
"""

from __future__ import annotations

import math
import numbers

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _linalg

__all__ = [
    "as_real_array",
    "StateError",
    "check_vector",
    "check_joint_vector",
    "check_matrix",
    "check_square",
    "check_states",
    "check_torque_limits",
    "check_direction",
    "check_mass_matrix",
    "check_number",
    "format_count",
    "check_fraction",
    "check_count",
    "check_steps",
    "MAX_POINTS",
    "MAX_STEPS",
    "MAX_SWEEP_STATES",
    "MAX_BINS",
    "MAX_WORST",
    "MAX_CHUNK_SIZE",
    "MAX_BUDGET",
    "MAX_WORKERS",
    "MAX_INSTANTS",
    "MAX_REFINE_LEVELS",
    "MAX_REFINE_POINTS",
    "MAX_LINE_CHARS",
    "MAX_POLICY_BYTES",
    "DEFAULT_TIMEOUT",
    "MAX_TIMEOUT",
    "check_timeout",
]

SYMMETRY_RTOL = 1e-9
"""A mass matrix may differ from its transpose by this much of its largest entry."""

CONDITION_RTOL = 1e-7
"""A mass matrix whose Cholesky diagonal spreads by more than this factor (condition
number about 1e14) counts as singular."""


class StateError(ValueError):
    """Bad terms at one state of a stack; the message names the state when there are several.

    Attributes
    ----------
    reason : str
        What is wrong, without the state.
    state : int
        Index of the first bad state.
    states : int
        Number of states of the stack (the message omits the index for one).
    """

    def __init__(self, reason: str, *, state: int = 0, states: int = 1) -> None:
        self.reason, self.state, self.states = reason, int(state), int(states)
        super().__init__(f"state {self.state}: {reason}" if self.states > 1 else reason)

    def shifted(self, start: int, states: int) -> StateError:
        """The same error for a chunk that starts at row ``start`` of ``states`` rows."""
        return StateError(self.reason, state=self.state + start, states=states)


def _finite(name: str, arr: NDArray[np.float64]) -> NDArray[np.float64]:
    if not np.logical_and.reduce(np.isfinite(arr), axis=None):
        raise ValueError(f"{name} must contain only finite numbers, got {arr.tolist()}")
    return arr


def as_real_array(name: str, value: ArrayLike) -> NDArray[np.float64]:
    """``value`` as a float64 array; refuses text, booleans and complex numbers.

    ``np.array(["1", "2"], dtype=float)`` reads text as numbers and complex
    input loses its imaginary part with only a warning: neither is what a
    caller who passed them meant.
    """
    if type(value) is np.ndarray and value.dtype == np.float64:  # the common case, cheaply
        return value.copy()
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError) as exc:  # ragged nested sequences
        raise ValueError(f"{name} must be numeric, got {_short(value)}") from exc
    kind = arr.dtype.kind
    if kind == "O" and all(
        isinstance(v, numbers.Real) and not isinstance(v, bool | np.bool_) for v in arr.flat
    ):
        kind = "f"  # Fractions, sympy Floats: real numbers in Python objects
    if kind == "c":
        raise ValueError(f"{name} must be real, got complex numbers")
    if kind not in "iuf":
        what = {"U": "text", "S": "bytes", "b": "booleans"}.get(kind, "non-numbers")
        raise ValueError(f"{name} must be numeric, got {what}: {_short(value)}")
    return arr.astype(np.float64)


def _short(value) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def check_vector(name: str, value: ArrayLike, size: int | None = None) -> NDArray[np.float64]:
    """Return ``value`` as a finite float64 vector, optionally of a given length.

    Parameters
    ----------
    name : str
        Argument name used in the error message.
    value : array_like, shape (size,)
        The vector to check.
    size : int, optional
        Required length.

    Returns
    -------
    (size,) ndarray of float64

    Raises
    ------
    ValueError
        If ``value`` is not one-dimensional, has the wrong length or is not finite.
    """
    arr = as_real_array(name, value)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be a vector, got an array of shape {arr.shape}")
    if size is not None and arr.shape[0] != size:
        raise ValueError(f"{name} must have {size} entries, got {arr.shape[0]}")
    return _finite(name, arr)


def check_joint_vector(name: str, value: ArrayLike, robot) -> NDArray[np.float64]:
    """A finite (n,) vector with one entry per joint of ``robot``; the message names the robot."""
    arr = as_real_array(name, value)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be a vector, got an array of shape {arr.shape}")
    if arr.shape[0] != robot.n:
        raise ValueError(f"{name} must have {robot.n} entries for {robot.name}, got {arr.shape[0]}")
    return _finite(name, arr)


def check_matrix(
    name: str, value: ArrayLike, shape: tuple[int | None, int | None] = (None, None)
) -> NDArray[np.float64]:
    """Return ``value`` as a finite float64 matrix of the given shape.

    ``None`` in ``shape`` accepts any size along that axis.
    """
    arr = as_real_array(name, value)
    if arr.ndim != 2:
        raise ValueError(f"{name} must be a 2-D array, got an array of shape {arr.shape}")
    for axis, want in enumerate(shape):
        if want is not None and arr.shape[axis] != want:
            expected = tuple("*" if s is None else s for s in shape)
            raise ValueError(f"{name} must have shape {expected}, got {arr.shape}")
    return _finite(name, arr)


def check_square(name: str, value: ArrayLike, size: int | None = None) -> NDArray[np.float64]:
    """Return ``value`` as a finite square float64 matrix."""
    arr = check_matrix(name, value, (size, size))
    if arr.shape[0] != arr.shape[1]:
        raise ValueError(f"{name} must be square, got shape {arr.shape}")
    return arr


def check_states(
    n: int, Q: ArrayLike, QD: ArrayLike | None = None, *, names: tuple[str, str] = ("Q", "QD")
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return joint positions and velocities as finite ``(N, n)`` arrays (QD zero by default)."""
    Q = check_matrix(names[0], Q, (None, n))
    if QD is None:
        return Q, np.zeros_like(Q)
    QD = check_matrix(names[1], QD, (None, n))
    if QD.shape != Q.shape:
        raise ValueError(f"{names[1]} must have the shape of {names[0]} {Q.shape}, got {QD.shape}")
    return Q, QD


def check_direction(name: str, value: ArrayLike, size: int) -> NDArray[np.float64]:
    """Return ``value`` normalized to unit length; reject the zero vector.

    Any non-zero finite vector is a direction, however long or short: it is
    scaled by its largest entry before its norm is taken, so neither
    ``[1e308, 1e308]`` nor ``[1e-320, 0]`` overflows or underflows.
    """
    arr = check_vector(name, value, size)
    largest = float(np.max(np.abs(arr))) if arr.size else 0.0
    if largest == 0.0:
        raise ValueError(f"{name} must be a non-zero vector, got {arr.tolist()}")
    arr = arr / largest
    return arr / float(np.linalg.norm(arr))


def check_torque_limits(
    n: int,
    tau_limits: ArrayLike | None = None,
    *,
    tau_min: ArrayLike | None = None,
    tau_max: ArrayLike | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Resolve torque limits into a ``(tau_min, tau_max)`` pair.

    Either symmetric limits ``tau_limits`` (the diagonal of the paper's L,
    Eq. (8)), or the keyword pair ``tau_min=``/``tau_max=``, must be given.

    Returns
    -------
    tau_min, tau_max : (n,) ndarray
        With ``tau_min < tau_max`` element-wise.

    Raises
    ------
    ValueError
        If both or neither forms are given, a limit is not positive
        (symmetric form), or ``tau_min >= tau_max`` somewhere.
    """
    if tau_limits is not None:
        if tau_min is not None or tau_max is not None:
            raise ValueError("give either tau_limits or tau_min=/tau_max=, not both")
        lim = check_vector("tau_limits", tau_limits, n)
        if np.any(lim <= 0):
            raise ValueError(f"tau_limits must be positive, got {lim.tolist()}")
        return -lim, lim.copy()
    if tau_min is None or tau_max is None:
        raise ValueError(
            "torque limits are required: give tau_limits or both tau_min= and tau_max="
        )
    lo = check_vector("tau_min", tau_min, n)
    hi = check_vector("tau_max", tau_max, n)
    if np.any(hi <= lo):
        raise ValueError(
            f"tau_max must exceed tau_min for every joint, got tau_min={lo.tolist()}, "
            f"tau_max={hi.tolist()}"
        )
    return lo, hi


def check_mass_matrix(M: NDArray[np.float64]) -> NDArray[np.float64]:
    """Check that ``M (n, n)`` (or a stack ``(N, n, n)``) is symmetric positive definite.

    The one test of the package: symmetric to :data:`SYMMETRY_RTOL` of the
    largest entry, and a Cholesky factorization whose diagonal spreads by
    less than :data:`CONDITION_RTOL` (Cholesky succeeds on matrices that are
    singular to working precision; the spread of its diagonal bounds the
    conditioning from below, so this rejects condition numbers near 1e14).

    Returns
    -------
    The input, unchanged.

    Raises
    ------
    StateError
        Naming the first bad state of a stack of several (``state i: ...``).
    """
    stack = M if M.ndim == 3 else M[None]
    diag = _linalg.cholesky_diagonal(stack)  # NaN rows where the factorization fails
    if diag.shape[0] == 1:  # one state: Python floats are cheaper than numpy reductions
        d = diag[0].tolist()
        definite = math.isfinite(sum(d)) and min(d) > CONDITION_RTOL * max(d)
    elif diag.size <= 64:
        rows = diag.tolist()  # (min and max of a list skip a NaN that is not first)
        definite = all(math.isfinite(sum(d)) and min(d) > CONDITION_RTOL * max(d) for d in rows)
    else:
        lowest, highest = np.minimum.reduce(diag, axis=1), np.maximum.reduce(diag, axis=1)
        definite = bool(np.logical_and.reduce(lowest > CONDITION_RTOL * highest))
    transposed = stack.swapaxes(1, 2)
    if definite and np.logical_and.reduce((stack == transposed).ravel()):  # e.g. a robot's M
        return M
    with np.errstate(invalid="ignore"):  # a non-finite M fails both tests (NaN compares False)
        asym = np.maximum.reduce(abs(stack - transposed), axis=(1, 2))
        scale = np.maximum(1.0, np.maximum.reduce(abs(stack), axis=(1, 2)))
        symmetric = asym <= SYMMETRY_RTOL * scale
        ok = (diag.min(axis=1) > CONDITION_RTOL * diag.max(axis=1)) & symmetric
    if ok.all():
        return M
    i = int(np.flatnonzero(~ok)[0])
    if asym[i] > SYMMETRY_RTOL * scale[i]:
        reason = "M must be symmetric (a mass matrix), got an asymmetric matrix"
    else:
        reason = (
            "M must be positive definite; a singular mass matrix usually means a moving link "
            "without mass or inertia"
        )
    raise StateError(reason, state=i, states=len(stack))


def check_number(
    name: str, value, *, minimum: float | None = None, positive: bool = False, unit: str = ""
) -> float:
    """Return ``value`` as a finite float, optionally ``>= minimum`` or ``> 0``."""
    kind = " positive" if positive else " non-negative" if minimum == 0 else ""
    message = f"{name} must be a finite{kind} number{f' in {unit}' if unit else ''}, got {value!r}"
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(message) from None
    if isinstance(value, bool | np.bool_ | str | bytes) or not math.isfinite(v):
        raise ValueError(message)
    if (positive and v <= 0) or (minimum is not None and v < minimum):
        raise ValueError(message)
    return v


def check_fraction(name: str, value, *, allow_zero: bool = False) -> float:
    """Return ``value`` as a float in (0, 1] (or [0, 1] with ``allow_zero``)."""
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):
        v = math.nan
    low_ok = v >= 0.0 if allow_zero else v > 0.0
    if not (low_ok and v <= 1.0):
        interval = "[0, 1]" if allow_zero else "(0, 1]"
        raise ValueError(f"{name} must lie in {interval}, got {value!r}")
    return v


# --- Resource bounds: the largest size a user may ask for, and why ------------------------
#
# Every count, size or duration a user can type (command-line options and the matching
# library arguments) is checked against one of these before anything is allocated or
# started.  Each limit is far above any use the package was written for, and low enough
# that the work it allows fits in memory and finishes within about a day.

MAX_POINTS = 100_000
"""Samples of a self-motion (``posture --points`` per branch, ``--max-points``): the
posture search keeps every sampled polytope, about 2.5 kB each; 100 000 points on both
branches of the planar arm take about 20 s and 0.5 GB."""

MAX_STEPS = 10_000_000
"""States of one sequence held in memory: simulated steps (``duration / dt``; 10^4 s at
the default step, 60 n bytes per step of logs) and rows of a trajectory CSV file."""

MAX_SWEEP_STATES = 10**10
"""States of one sweep (``--samples``, ``--grid K`` gives K^n): about a week on one core
for a 7-joint arm, a few hours on a cluster.  A sweep keeps only statistics, so the
bound is on time, not memory."""

MAX_BINS = 10_000
"""Histogram bins of a sweep: a histogram with more bars is unreadable and slow to draw."""

MAX_WORST = 100_000
"""Worst states a sweep keeps and lists (``--worst``): a list, not a copy of the sweep."""

MAX_CHUNK_SIZE = 100_000
"""States analysed in one batch (``--chunk-size``): about 10 kB each for a 7-joint arm, so
1 GB at this size; larger chunks are no faster."""

MAX_BUDGET = 1_000_000
"""Rollouts of a policy search (``lift --budget``) and its population size: about a day
on one core for the 5 s lift."""

MAX_WORKERS = 256
"""Processes started on this machine (``lift --workers``, ``sweep --workers``): each loads
numpy and pinocchio; more than this exhausts memory before it helps."""

MAX_INSTANTS = 100
"""Instants at which ``trajectory --instants`` draws a polytope: one figure and four files
each."""

MAX_REFINE_LEVELS = 50
"""Levels of a posture refinement: the bracket shrinks by about ``points / 2`` per level,
so 50 levels are far below double precision."""

MAX_REFINE_POINTS = 1_000
"""Points per level of a posture refinement."""

MAX_LINE_CHARS = 1 << 20
"""Characters of one line of a states CSV file (1 MiB): a row of a robot's states is a
few hundred characters; a longer line (e.g. from a binary file) is refused before it is
split into cells."""

MAX_POLICY_BYTES = 1 << 20
"""Size of a policy JSON file (1 MiB); a policy is a few kB."""

DEFAULT_TIMEOUT = 30.0
"""Seconds to wait for one answer from a Dask scheduler or its workers (``sweep
--timeout``), as Dask's own connect timeout."""

MAX_TIMEOUT = 3600.0
"""The longest such wait: an answer that takes more than an hour is not coming."""


def check_timeout(name: str, value) -> float:
    """A finite wait in seconds, positive and at most :data:`MAX_TIMEOUT`."""
    seconds = check_number(name, value, positive=True, unit="s")
    if seconds > MAX_TIMEOUT:
        raise ValueError(
            f"{name} must be at most {MAX_TIMEOUT:g} s (an answer that takes longer is not "
            f"coming), got {seconds:g}"
        )
    return seconds


def format_count(value: int) -> str:
    """A whole number for a message: ``1,000`` below 1e15, ``1e+30``, or ``about 1e400``
    beyond a float (an ``int`` may be, and formatting it as a float would overflow)."""
    if value < 10**15:
        return f"{value:,}"
    if value < 10**300:
        return f"{value:.3g}"
    return f"about 1e{len(str(value)) - 1}"


def check_count(name: str, value, *, maximum: int, why: str = "", minimum: int = 1) -> int:
    """Return ``value`` as an ``int`` in ``[minimum, maximum]``; the message says the limit and why.

    Parameters
    ----------
    name : str
        Argument name used in the error message.
    value : int-like
        Booleans and fractions are refused.
    maximum : int
        One of the ``MAX_*`` bounds of this module.
    why : str, optional
        The reason for the bound, quoted in parentheses after it.
    minimum : int, default 1

    Raises
    ------
    ValueError
        ``name must be an integer >= minimum, got ...`` or
        ``name must be at most maximum (why), got ...``.
    """
    kind = "a positive integer" if minimum == 1 else f"an integer >= {minimum}"
    if isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be {kind}, got {value!r}")
    try:
        as_int = int(value)
        exact = as_int == value
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"{name} must be {kind}, got {value!r}") from None
    if not exact or as_int < minimum:
        raise ValueError(f"{name} must be {kind}, got {value!r}")
    if as_int > maximum:
        reason = f" ({why})" if why else ""
        shown = format_count(as_int)
        raise ValueError(f"{name} must be at most {maximum:,}{reason}, got {shown}")
    return as_int


def check_steps(duration: float, dt: float, *, maximum: int = MAX_STEPS) -> int:
    """The number of steps ``round(duration / dt)`` of a fixed-step run, at most ``maximum``.

    ``duration`` and ``dt`` are finite positive numbers (checked by the caller);
    the ratio may still overflow (``1e308 / 1e-10``), which counts as too many.

    Raises
    ------
    ValueError
        Saying the limit, the memory it stands for and the ratio asked for.
    """
    ratio = duration / dt
    if not ratio <= maximum + 0.5:  # also inf
        raise ValueError(
            f"duration / dt must be at most {maximum:.0e} steps (the logs take 60 n bytes "
            f"per step), got {duration:g} s / {dt:g} s = {ratio:.3g}"
        )
    return round(ratio)
