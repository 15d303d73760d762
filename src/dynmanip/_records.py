"""Building frozen result dataclasses without their per-field cost.

A frozen dataclass's ``__init__`` sets each field through
``object.__setattr__``, which costs about as much as a small numpy operation
per field; for the dozen result objects of one :func:`~dynmanip.analyze` call
that is a tenth of its time.  :func:`build` fills the instance dictionary in
one step instead.  It skips ``__init__`` (and any ``__post_init__``), so use
it only where the values are known to be valid: inside the package, after
validation.  The objects are the same as those ``__init__`` makes.
"""

from __future__ import annotations

from typing import Any, TypeVar

__all__ = ["build"]

T = TypeVar("T")


def build(cls: type[T], **values: Any) -> T:
    """An instance of the dataclass ``cls`` with ``values`` (every field, by name)."""
    obj = object.__new__(cls)
    obj.__dict__.update(values)
    return obj
