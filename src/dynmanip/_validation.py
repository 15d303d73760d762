"""Input checks shared by the public functions.

Every public function validates its inputs here, at the boundary, so that the
geometry below can assume finite float64 arrays of the right shape.  Each check
raises :class:`ValueError` naming the argument and what was expected.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "check_vector",
    "check_matrix",
    "check_square",
    "check_torque_limits",
    "check_direction",
]


def _finite(name: str, arr: NDArray[np.float64]) -> NDArray[np.float64]:
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} must contain only finite numbers, got {arr.tolist()}")
    return arr


def _as_float(name: str, value: ArrayLike) -> NDArray[np.float64]:
    try:
        return np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric, got {value!r}") from exc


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
    arr = _as_float(name, value)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be a vector, got an array of shape {arr.shape}")
    if size is not None and arr.shape[0] != size:
        raise ValueError(f"{name} must have {size} entries, got {arr.shape[0]}")
    return _finite(name, arr)


def check_matrix(
    name: str, value: ArrayLike, shape: tuple[int | None, int | None] = (None, None)
) -> NDArray[np.float64]:
    """Return ``value`` as a finite float64 matrix of the given shape.

    ``None`` in ``shape`` accepts any size along that axis.
    """
    arr = _as_float(name, value)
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


def check_direction(name: str, value: ArrayLike, size: int) -> NDArray[np.float64]:
    """Return ``value`` normalized to unit length; reject the zero vector."""
    arr = check_vector(name, value, size)
    norm = float(np.linalg.norm(arr))
    if norm <= 1e-12:
        raise ValueError(f"{name} must be a non-zero vector, got {arr.tolist()}")
    return arr / norm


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
