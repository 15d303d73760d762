"""Result dataclasses: building them without their per-field cost, and showing them short.

A frozen dataclass's ``__init__`` sets each field through
``object.__setattr__``, which costs about as much as a small numpy operation
per field; for the dozen result objects of one :func:`~dynmanip.analyze` call
that is a tenth of its time.  :func:`build` fills the instance dictionary in
one step instead.  It skips ``__init__`` (and any ``__post_init__``), so use
it only where the values are known to be valid: inside the package, after
validation.  The objects are the same as those ``__init__`` makes.

:func:`summary_repr` gives results a repr of one line (robot, state, the
headline numbers, array shapes) instead of every array they hold.
"""

from __future__ import annotations

from typing import Any, TypeVar

import numpy as np

__all__ = ["build", "short", "summary_repr"]

_INLINE = 8  # arrays up to this many entries are shown; larger ones by their shape

T = TypeVar("T")


def build(cls: type[T], **values: Any) -> T:
    """An instance of the dataclass ``cls`` with ``values`` (every field, by name)."""
    obj = object.__new__(cls)
    obj.__dict__.update(values)
    return obj


def short(value: Any) -> str:
    """``value`` as a one-line repr shows it: 4 significant digits, big arrays by shape."""
    if isinstance(value, float | np.floating):
        return f"{float(value):.4g}"
    if isinstance(value, np.ndarray):
        if value.size <= _INLINE and value.ndim <= 1:
            return "[" + ", ".join(short(v) for v in value.tolist()) + "]"
        return f"<{value.dtype.name} array {value.shape}>"
    if isinstance(value, list | tuple) and len(value) > _INLINE:
        return f"<{len(value)} {type(value).__name__} items>"
    return repr(value)


def summary_repr(obj: Any, **items: Any) -> str:
    """``Name(key=value, ...)`` with each value through :func:`short`."""
    body = ", ".join(f"{key}={short(value)}" for key, value in items.items())
    return f"{type(obj).__name__}({body})"
