"""Results of the capability analysis: one state (:class:`CapabilityAnalysis`), N states
(:class:`BatchAnalysis`)."""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import NDArray

from .._records import summary_repr
from ..capability import AccelerationPolytope
from ..dynamics import DynamicsTerms
from ..ellipsoid import Ellipsoid, kinematic_ellipsoid
from ..zonotope import ZonotopeBatch

__all__ = ["CapabilityAnalysis", "DirectionalCapability", "BatchAnalysis"]


@dataclass(frozen=True)
class DirectionalCapability:
    """Largest acceleration along a unit direction.

    Attributes
    ----------
    direction : (m,) ndarray
        Unit direction.
    max : float or None
        Largest t with ``t * direction`` in the polytope (m/s^2); ``None``
        when the line misses the polytope.
    """

    direction: NDArray[np.float64]
    max: float | None

    def __repr__(self) -> str:
        return summary_repr(self, direction=self.direction, max=self.max)


@dataclass(frozen=True)
class CapabilityAnalysis:
    """Acceleration capability of an arm at one state (q, qd).

    Attributes
    ----------
    robot : str
        Robot name.
    terms : DynamicsTerms
        M, C, G, J, jdot_qdot and x at the state.
    x_vel, x_grav, x_bias : (m,) ndarray
        Biases of Eqs. (6), (7) and (12), in m/s^2; ``x_bias`` includes
        ``x_fric``.
    polytope : AccelerationPolytope
        Acceleration polytope corrected for gravity and velocity.
    ellipsoid : Ellipsoid
        Weighted dynamic manipulability ellipsoid centred on ``x_bias``.
    ellipsoid_gravity_only : Ellipsoid
        The same ellipsoid centred on ``x_grav`` (the robot at rest).
    kinematic_ellipsoid : Ellipsoid
        ``{J qd : |qd| <= 1}`` (computed when first asked for).
    radius : float
        Acceleration radius r* at this state; NaN where it is undefined (see
        ``radius_undefined``).
    margin : float
        Signed distance from zero acceleration to the polytope boundary
        (measured under ``task_scale``; NaN where undefined).
    directional : DirectionalCapability or None
        Present when a direction was asked for.
    task_axes : tuple of str
        Names of the task components (``robot.task_axes``; empty for plain
        arrays).
    task_scale : (m,) ndarray or None
        The weights r* and the margin were measured under (None: the task's
        own units).
    radius_undefined : str or None
        Why r* and the margin are NaN (a task mixing m/s^2 and rad/s^2
        without ``task_scale``); None when they are defined.
    tau_min, tau_max : (n,) ndarray
        The torque limits in effect at this state (the peak limits cut by the
        motors' torque-speed lines, :mod:`dynmanip.actuators`), N m.
    x_fric : (m,) ndarray
        Friction bias ``-J M^-1 tau_f`` (zero without friction), m/s^2.
    qd_within_limits : bool
        False when a joint moves faster than its speed limit (the analysis is
        still of this state; the flag says the state is not admissible).
    over_speed_joints : tuple of int
        Indices (from 0) of the joints beyond their speed limits.
    """

    robot: str
    terms: DynamicsTerms
    x_vel: NDArray[np.float64]
    x_grav: NDArray[np.float64]
    x_bias: NDArray[np.float64]
    polytope: AccelerationPolytope
    ellipsoid: Ellipsoid
    ellipsoid_gravity_only: Ellipsoid
    radius: float
    margin: float
    directional: DirectionalCapability | None = None
    task_axes: tuple[str, ...] = ()
    task_scale: NDArray[np.float64] | None = None
    radius_undefined: str | None = None
    tau_min: NDArray[np.float64] | None = None
    tau_max: NDArray[np.float64] | None = None
    x_fric: NDArray[np.float64] | None = None
    qd_within_limits: bool = True
    over_speed_joints: tuple[int, ...] = ()

    def __repr__(self) -> str:
        p = self.polytope
        extra = {} if self.directional is None else {"directional": self.directional.max}
        if not self.qd_within_limits:
            extra["over_speed_joints"] = self.over_speed_joints
        return summary_repr(
            self,
            robot=self.robot,
            q=self.terms.q,
            qd=self.terms.qd,
            radius=self.radius,
            margin=self.margin,
            x_vel=self.x_vel,
            x_grav=self.x_grav,
            polytope=f"rank {p.rank}, {len(p.offsets)} facets",
            **extra,
        )

    @functools.cached_property
    def kinematic_ellipsoid(self) -> Ellipsoid:
        """The kinematic manipulability ellipsoid ``{J qd : |qd| <= 1}``."""
        return kinematic_ellipsoid(self.terms.J)

    def to_dict(self, *, vertices: bool | None = None) -> dict:
        """The JSON form printed by ``dynmanip analyze --json`` (nested lists, SI units).

        Parameters
        ----------
        vertices : bool, optional
            Include the polytope's vertices; by default only for m <= 3 (a
            6-D polytope of a 7-joint arm has hundreds), otherwise
            ``polytope.vertices`` is null and ``polytope.vertices_enumerated``
            false.  r* and the margin are null where undefined, with the
            reason in ``radius_undefined``.
        """
        t = self.terms
        m = self.x_bias.shape[0]
        with_vertices = m <= 3 if vertices is None else bool(vertices)

        def ell(e: Ellipsoid) -> dict:
            return {"center": e.center.tolist(), "axes": e.axes.tolist(), "radii": e.radii.tolist()}

        out = {
            "robot": self.robot,
            "q": t.q.tolist(),
            "qd": t.qd.tolist(),
            "M": t.M.tolist(),
            "C": t.C.tolist(),
            "G": t.G.tolist(),
            "J": t.J.tolist(),
            "jdot_qdot": t.jdot_qdot.tolist(),
            "x_vel": self.x_vel.tolist(),
            "x_grav": self.x_grav.tolist(),
            "x_bias": self.x_bias.tolist(),
            "task_axes": list(self.task_axes),
            "task_scale": None if self.task_scale is None else self.task_scale.tolist(),
            "polytope": {
                "vertices": self.polytope.vertices.tolist() if with_vertices else None,
                "vertices_enumerated": with_vertices,
                "normals": self.polytope.normals.tolist(),
                "offsets": self.polytope.offsets.tolist(),
                "centroid": self.polytope.centroid.tolist(),
            },
            "ellipsoid": ell(self.ellipsoid),
            "ellipsoid_gravity_only": ell(self.ellipsoid_gravity_only),
            "radius": None if np.isnan(self.radius) else self.radius,
            "margin": None if np.isnan(self.margin) else self.margin,
        }
        if self.radius_undefined is not None:
            out["radius_undefined"] = self.radius_undefined
        for key in ("tau_min", "tau_max", "x_fric"):
            value = getattr(self, key)
            if value is not None:
                out[key] = value.tolist()
        out["qd_within_limits"] = bool(self.qd_within_limits)
        out["over_speed_joints"] = list(self.over_speed_joints)
        if self.directional is not None:
            out["directional"] = {
                "direction": self.directional.direction.tolist(),
                "max": self.directional.max,
            }
        return out


@dataclass(frozen=True)
class BatchAnalysis:
    """Acceleration capability at N states, as arrays (one row per state).

    The fields are those of :class:`CapabilityAnalysis`, stacked; units m/s^2
    unless stated.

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
        True where the state's generators were in generic position (the
        closed forms applied).
    polytopes : ZonotopeBatch or None
        The polytopes themselves (with ``polytopes=True``):
        ``polytopes.item(i, AccelerationPolytope)`` is state i's.
    radius_undefined : str or None
        Why ``radius`` and ``margin`` are NaN (a mixed-unit task without
        weights); None when they are defined.
    tau_min, tau_max : (N, n) ndarray
        Torque limits in effect at each state (:mod:`dynmanip.actuators`), N m.
    x_fric : (N, m) ndarray
        Friction bias ``-J M^-1 tau_f`` (included in ``x_bias``).
    qd_within_limits : (N,) bool ndarray
        False where a joint moves faster than its speed limit.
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
    polytopes: ZonotopeBatch | None = None
    radius_undefined: str | None = None
    tau_min: NDArray[np.float64] | None = None
    tau_max: NDArray[np.float64] | None = None
    x_fric: NDArray[np.float64] | None = None
    qd_within_limits: NDArray[np.bool_] | None = None

    def __len__(self) -> int:
        return int(self.q.shape[0])

    def __repr__(self) -> str:
        N, n = self.q.shape
        spread = {}
        if N and self.radius_undefined is None:
            lo, mid, hi = np.percentile(self.radius, [0, 50, 100])
            spread["radius"] = f"min {lo:.4g}, median {mid:.4g}, max {hi:.4g}"
        return summary_repr(
            self,
            robot=self.robot,
            states=N,
            n=n,
            m=self.x.shape[1],
            **spread,
            flat=int(np.count_nonzero(self.rank < self.x.shape[1])),
        )

    def columns(self, axis_names: Sequence[str] | None = None) -> dict[str, NDArray]:
        """Per-state columns for a CSV: name -> (N,) array (q, qd, x, biases, r*, margin, ...).

        Parameters
        ----------
        axis_names : sequence of str, optional
            Names of the task axes, e.g. ``["x", "z"]`` for a robot with
            ``axes == (0, 2)`` (``robot.task_axes``).  By default "x", "y",
            "z" in order for m <= 3, else 1..m.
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
            axes = "xyz"[:m] if m <= 3 else None  # robot.task_axes names them all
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
        if self.x_fric is not None:
            for j in range(self.x_fric.shape[1]):
                cols[f"x_fric_{axes[j] if axes else j + 1}"] = self.x_fric[:, j]
        for name in ("tau_min", "tau_max"):
            arr = getattr(self, name)
            for j in range(0 if arr is None else arr.shape[1]):
                cols[f"{name}{j + 1}"] = arr[:, j]
        if self.qd_within_limits is not None:
            cols["qd_within_limits"] = self.qd_within_limits.astype(np.int64)
        return cols

    @classmethod
    def concatenate(cls, parts: Sequence[BatchAnalysis]) -> BatchAnalysis:
        """The analyses of consecutive chunks of states, joined."""
        first = parts[0]
        if len(parts) == 1:
            return first
        values = {}
        for f in fields(cls):
            value = getattr(first, f.name)
            if f.name in ("robot", "direction", "radius_undefined") or value is None:
                values[f.name] = value
            elif f.name == "polytopes":
                values[f.name] = ZonotopeBatch.concatenate([p.polytopes for p in parts])
            else:
                values[f.name] = np.concatenate([getattr(p, f.name) for p in parts])
        return cls(**values)
