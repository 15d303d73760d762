"""Switching proportional-derivative control on joint positions (case study C).

The controller of Rosenstein & Barto (IJCAI 2001), cited as [12] in the
paper: until the switch time the joints are driven by one set of PD
controllers towards one reference posture, afterwards by a second set
towards a second posture,

.. math:: \\tau = \\mathrm{clip}\\big(K_p^{(s)} (q^{(s)}_{ref} - q) - K_d^{(s)} \\dot q,
          \\; \\tau_{min}, \\tau_{max}\\big), \\qquad s = 1 \\text{ if } t < t_s \\text{ else } 2

with diagonal gains (optionally with the position error taken modulo 2 pi,
``wrap=True``).  The two reference postures, the four gain vectors and
the switch time are the policy's parameters, found by trial and error
(:func:`~dynmanip.lift.policy_search`).  :class:`SwitchingPDPolicy` is the policy; it
reads and writes the JSON policy files that ``dynmanip lift`` produces.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import MAX_POLICY_BYTES

__all__ = ["SwitchingPDPolicy", "POLICY_FORMAT"]

POLICY_FORMAT = "dynmanip.switching_pd/1"
"""Value of the ``format`` key of a policy file."""

_VECTORS = ("q_ref1", "kp1", "kd1", "q_ref2", "kp2", "kd2")


@dataclass(frozen=True, eq=False)
class SwitchingPDPolicy:
    """Two sets of joint PD controllers and the time to switch between them.

    Attributes
    ----------
    q_ref1, q_ref2 : (n,) ndarray
        Reference postures of the two phases in rad.
    kp1, kp2 : (n,) ndarray
        Proportional gains in N m / rad, non-negative.
    kd1, kd2 : (n,) ndarray
        Derivative gains in N m s / rad, non-negative.
    t_switch : float
        Switch time in s, non-negative.
    wrap : bool, default False
        Take the position errors ``q_ref - q`` modulo 2 pi, in [-pi, pi), so
        that a joint that has turned a full revolution is not driven back
        around.  By default the raw difference is used, as in [12]: then the
        reference of the base joint also says which way round the arm swings.
    tau_min, tau_max : (n,) ndarray or None
        Torque limits to clip at; ``None`` leaves the torque unclipped (the
        simulator saturates it at the robot's limits anyway).
    metadata : dict
        Free-form provenance (seed, command line, search budget, cost, ...);
        written to and read from the JSON file, not used for control.

    Examples
    --------
    >>> p = SwitchingPDPolicy.upright_hold(3, t_switch=0.5)
    >>> p(0.0, np.array([np.pi / 2, 0, 0]), np.zeros(3)).round(2).tolist()  # at the reference
    [0.0, 0.0, 0.0]
    >>> p(0.0, np.zeros(3), np.zeros(3)).round(2).tolist()  # unit gain times the pi/2 error
    [1.57, 0.0, 0.0]
    """

    q_ref1: NDArray[np.float64]
    kp1: NDArray[np.float64]
    kd1: NDArray[np.float64]
    q_ref2: NDArray[np.float64]
    kp2: NDArray[np.float64]
    kd2: NDArray[np.float64]
    t_switch: float
    wrap: bool = False
    tau_min: NDArray[np.float64] | None = None
    tau_max: NDArray[np.float64] | None = None
    metadata: dict[str, Any] = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        values = {name: _param_vector(name, getattr(self, name)) for name in _VECTORS}
        sizes = {v.size for v in values.values()}
        if len(sizes) != 1:
            shapes = {k: v.size for k, v in values.items()}
            raise ValueError(f"policy parameters must all have the same length, got {shapes}")
        for name in ("kp1", "kd1", "kp2", "kd2"):
            if np.any(values[name] < 0):
                raise ValueError(f"{name} must be non-negative, got {values[name].tolist()}")
        for name, v in values.items():
            object.__setattr__(self, name, v)
        t_switch = _param_scalar("t_switch", self.t_switch)
        if t_switch < 0:
            raise ValueError(f"t_switch must be non-negative, got {t_switch}")
        object.__setattr__(self, "t_switch", t_switch)
        n = values["kp1"].size
        if (self.tau_min is None) != (self.tau_max is None):
            raise ValueError("give both tau_min and tau_max, or neither")
        if self.tau_min is not None:
            lo = _param_vector("tau_min", self.tau_min, n)
            hi = _param_vector("tau_max", self.tau_max, n)
            if np.any(lo >= hi):
                raise ValueError(f"tau_min must be below tau_max, got {lo.tolist()}, {hi.tolist()}")
            object.__setattr__(self, "tau_min", lo)
            object.__setattr__(self, "tau_max", hi)

    def __eq__(self, other: object) -> bool:
        """Equal parameters and limits (metadata is ignored)."""
        if not isinstance(other, SwitchingPDPolicy):
            return NotImplemented
        if self.n != other.n or not np.array_equal(self.to_vector(), other.to_vector()):
            return False
        if self.wrap != other.wrap:
            return False
        return _same(self.tau_min, other.tau_min) and _same(self.tau_max, other.tau_max)

    __hash__ = None  # mutable-array fields: not hashable

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.kp1.size)

    def phase(self, t: float) -> int:
        """1 before the switch time, 2 from it on."""
        return 1 if t < self.t_switch else 2

    def __call__(
        self, t: float, q: NDArray[np.float64], qd: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """The torque at time ``t`` and state ``(q, qd)``, shape (n,), clipped if limits are set."""
        if t < self.t_switch:
            q_ref, kp, kd = self.q_ref1, self.kp1, self.kd1
        else:
            q_ref, kp, kd = self.q_ref2, self.kp2, self.kd2
        e = q_ref - q
        if self.wrap:
            e = (e + math.pi) % (2 * math.pi) - math.pi
        tau = kp * e - kd * qd
        if self.tau_min is not None:
            tau = np.minimum(np.maximum(tau, self.tau_min), self.tau_max)
        return tau

    def with_limits(self, tau_min: ArrayLike, tau_max: ArrayLike) -> SwitchingPDPolicy:
        """The same policy clipping its torque at ``[tau_min, tau_max]``."""
        return _replace(self, tau_min=tau_min, tau_max=tau_max)

    # ----------------------------------------------------------- vector form
    def to_vector(self) -> NDArray[np.float64]:
        """All parameters as one vector ``[q_ref1, kp1, kd1, q_ref2, kp2, kd2, t_switch]``."""
        return np.concatenate([getattr(self, name) for name in _VECTORS] + [[self.t_switch]])

    @classmethod
    def from_vector(cls, theta: ArrayLike, n: int, **kwargs) -> SwitchingPDPolicy:
        """The inverse of :meth:`to_vector` for ``n`` joints (``6 n + 1`` entries)."""
        theta = _param_vector("theta", theta, 6 * n + 1)
        parts = {name: theta[i * n : (i + 1) * n] for i, name in enumerate(_VECTORS)}
        return cls(**parts, t_switch=float(theta[-1]), **kwargs)

    @classmethod
    def upright_hold(cls, n: int, *, t_switch: float = 0.0) -> SwitchingPDPolicy:
        """Both phases holding a planar chain straight up (q = [pi/2, 0, ...]) with unit gains."""
        up = np.zeros(n)
        up[0] = math.pi / 2
        ones = np.ones(n)
        return cls(up, ones, ones, up, ones, ones, t_switch)

    # ------------------------------------------------------------------ JSON
    def to_dict(self) -> dict[str, Any]:
        """The JSON form: ``{"format", "policy": {...}, **metadata}``."""
        params: dict[str, Any] = {name: getattr(self, name).tolist() for name in _VECTORS}
        params["t_switch"] = self.t_switch
        params["wrap"] = self.wrap
        out: dict[str, Any] = {"format": POLICY_FORMAT, "policy": params}
        if self.tau_min is not None:
            out["tau_min"] = self.tau_min.tolist()
            out["tau_max"] = self.tau_max.tolist()
        for key, value in self.metadata.items():
            if key not in out:
                out[key] = value
        return out

    @classmethod
    def from_dict(cls, data: Any) -> SwitchingPDPolicy:
        """Read the form written by :meth:`to_dict`.

        Raises
        ------
        ValueError
            If the format tag is wrong or a parameter is missing, not
            numeric, non-finite, of the wrong length or negative (gains,
            switch time).
        """
        if not isinstance(data, dict):
            raise ValueError(f"policy must be a JSON object, got {type(data).__name__}")
        fmt = data.get("format")
        if fmt != POLICY_FORMAT:
            raise ValueError(f"policy format must be {POLICY_FORMAT!r}, got {_brief(fmt)}")
        params = data.get("policy")
        if not isinstance(params, dict):
            raise ValueError("policy file has no 'policy' object with the parameters")
        missing = [k for k in (*_VECTORS, "t_switch") if k not in params]
        if missing:
            raise ValueError(f"policy is missing parameter(s): {', '.join(missing)}")
        kwargs: dict[str, Any] = {k: params[k] for k in (*_VECTORS, "t_switch")}
        wrap = params.get("wrap", False)
        if not isinstance(wrap, bool):
            raise ValueError(f"wrap must be true or false, got {_brief(wrap)}")
        kwargs["wrap"] = wrap
        if "tau_min" in data or "tau_max" in data:
            kwargs["tau_min"] = data.get("tau_min")
            kwargs["tau_max"] = data.get("tau_max")
        meta = {
            k: v for k, v in data.items() if k not in ("format", "policy", "tau_min", "tau_max")
        }
        return cls(**kwargs, metadata=meta)

    def to_json(self, path: str | os.PathLike) -> Path:
        """Write the policy (and its metadata) to a JSON file; returns the path."""
        from ..report import to_jsonable

        path = Path(path)
        text = json.dumps(to_jsonable(self.to_dict()), indent=2, allow_nan=False)
        path.write_text(text + "\n")
        return path

    @classmethod
    def from_json(cls, path: str | os.PathLike) -> SwitchingPDPolicy:
        """Read a policy file written by :meth:`to_json` (or ``dynmanip lift``).

        Raises
        ------
        ValueError
            If the file is missing, is not JSON, or fails :meth:`from_dict`.
        """
        path = Path(path)
        try:
            with path.open("rb") as fh:  # at most MAX_POLICY_BYTES + 1: /dev/zero is not read whole
                raw = fh.read(MAX_POLICY_BYTES + 1)
        except OSError as exc:
            raise ValueError(f"cannot read policy file {path}: {exc.strerror or exc}") from None
        if len(raw) > MAX_POLICY_BYTES:
            raise ValueError(
                f"policy file {path} is larger than {MAX_POLICY_BYTES:,} bytes; a policy is a "
                "few kB of JSON"
            )
        try:
            text = raw.decode("utf-8-sig")  # a byte-order mark is accepted, as in a states CSV
        except UnicodeDecodeError:
            raise ValueError(f"policy file {path} is not UTF-8 text (JSON)") from None
        try:
            # NaN/Infinity literals are parsed so that they can be rejected by name.
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ValueError(f"policy file {path} is not valid JSON: {exc}") from None
        except RecursionError:
            raise ValueError(
                f"policy file {path} nests arrays or objects too deeply to be a policy"
            ) from None
        try:
            return cls.from_dict(data)
        except ValueError as exc:
            raise ValueError(f"policy file {path}: {exc}") from None
        except RecursionError:
            raise ValueError(f"policy file {path}: a parameter nests lists too deeply") from None


def _brief(value: Any) -> str:
    """``repr(value)``, cut after 60 characters: a policy file's values can be long."""
    text = repr(value)
    return text if len(text) <= 60 else text[:60] + "..."


def _same(a, b) -> bool:
    if a is None or b is None:
        return a is None and b is None
    return bool(np.array_equal(a, b))


def _replace(policy: SwitchingPDPolicy, **changes) -> SwitchingPDPolicy:
    kwargs = {f.name: getattr(policy, f.name) for f in fields(policy)}
    kwargs.update(changes)
    return SwitchingPDPolicy(**kwargs)


def _param_vector(name: str, value: Any, size: int | None = None) -> NDArray[np.float64]:
    if value is None:
        raise ValueError(f"{name} is missing (null)")
    if isinstance(value, (str, bytes)) or (
        isinstance(value, (list, tuple)) and any(isinstance(v, (bool, str)) for v in value)
    ):
        raise ValueError(f"{name} must be a list of numbers, got {_brief(value)}")
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"{name} must be a list of numbers, got {_brief(value)}") from None
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"{name} must be a non-empty list of numbers, got {_brief(value)}")
    if size is not None and arr.size != size:
        raise ValueError(f"{name} must have {size} entries, got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must contain only finite numbers, got {arr.tolist()}")
    return arr


def _param_scalar(name: str, value: Any) -> float:
    if value is None or isinstance(value, (bool, str, bytes)):
        raise ValueError(f"{name} must be a number, got {_brief(value)}")
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"{name} must be a number, got {_brief(value)}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {_brief(value)}")
    return v
