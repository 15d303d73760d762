"""The explorer without a browser: control values in, analysis and drawing out.

:class:`Explorer` holds a robot (rebuilt when the page changes its payload or
gravity), the ranges of its controls, its presets and an optional recorded
trajectory.  :meth:`Explorer.frame` turns one state (q, qd) into a
:class:`Frame`: the :func:`dynmanip.analyze` result at that state and
everything the page shows of it -- the arm, the polytope, ellipsoids and ball
as triangle meshes at the drawing scale, the two bias arrows, the direction
line and the readouts.  The viser layer (:mod:`._app`) only copies a Frame
into the scene and the page.
"""

from __future__ import annotations

import html
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..analysis import CapabilityAnalysis, analyze
from ..robot import PlanarChain, is_angular
from ._geometry import (
    Mesh,
    Placement,
    ball_mesh,
    ellipsoid_mesh,
    polytope_edges,
    polytope_mesh,
)
from ._presets import Preset, presets_for

__all__ = [
    "DECIMALS",
    "Explorer",
    "Frame",
    "Readouts",
    "direction_from_angles",
    "nice_scale",
]

DECIMALS = 3
"""Decimals of the readouts on the page (m/s^2)."""

DEFAULT_SPEED = {"planar": 4.0, "spatial": 2.0}
"""Default range of the joint-velocity sliders, +- rad/s (Figure 2 sweeps to 4 rad/s)."""

LAYERS = {"polytope": -0.004, "gravity": -0.003, "ellipsoid": -0.002, "ball": -0.001}
"""Offsets (m) along a 2-D task plane's normal, so coplanar fills do not flicker."""


def nice_scale(value: float) -> float:
    """The largest of 1, 2, 5 times a power of ten that is at most ``value`` (> 0)."""
    if not value > 0 or not math.isfinite(value):
        return 1.0
    power = 10.0 ** math.floor(math.log10(value))
    for step in (5.0, 2.0, 1.0):
        if step * power <= value * (1 + 1e-12):
            return step * power
    return power


def direction_from_angles(m: int, azimuth_deg: float, elevation_deg: float = 0.0):
    """A unit task direction from angles in degrees.

    ``m = 2``: the angle from the first task axis towards the second;
    ``m = 3``: azimuth in the plane of the first two axes and elevation towards
    the third; ``m = 1``: the sign of ``cos(azimuth)``.
    """
    a, e = math.radians(azimuth_deg), math.radians(elevation_deg)
    if m == 1:
        return np.array([1.0 if math.cos(a) >= 0 else -1.0])
    if m == 2:
        return np.array([math.cos(a), math.sin(a)])
    return np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])


@dataclass(frozen=True)
class Readouts:
    """The numbers shown beside the scene, in m/s^2.

    Attributes
    ----------
    radius, margin : float
        r* and the signed margin.
    x_vel_norm, x_grav_norm : float
        ``|x_vel|`` and ``|x_grav|``.
    ratio : float
        ``|x_vel| / |x_grav|`` (inf when only velocity biases, nan when neither does).
    directional : float or None
        Best acceleration along the chosen direction (None when the line misses).
    direction : (m,) ndarray
    """

    radius: float
    margin: float
    x_vel_norm: float
    x_grav_norm: float
    ratio: float
    directional: float | None
    direction: NDArray[np.float64]

    @property
    def velocity_dominates(self) -> bool:
        """True when ``|x_vel| > |x_grav|``: velocity biases the polytope more than gravity."""
        return self.x_vel_norm > self.x_grav_norm

    def text(self) -> dict[str, str]:
        """Each readout as the page prints it (``DECIMALS`` decimals)."""

        def num(v: float) -> str:
            return f"{v:.{DECIMALS}f}"

        if math.isnan(self.ratio):
            ratio = "—"
        elif math.isinf(self.ratio):
            ratio = "∞"
        else:
            ratio = f"{self.ratio:.2f}"
        return {
            "radius": num(self.radius),
            "margin": num(self.margin),
            "x_vel_norm": num(self.x_vel_norm),
            "x_grav_norm": num(self.x_grav_norm),
            "ratio": ratio,
            "directional": "line misses" if self.directional is None else num(self.directional),
        }

    def html(self, scale: float, frame: int = 0) -> str:
        """The readout table of the page; each value in an element with id ``dm-<key>``.

        ``frame`` numbers the drawn frames (``data-frame``), so that a page
        can tell a new frame from an unchanged one.
        """
        t = self.text()
        d = ", ".join(f"{v:.2f}" for v in self.direction)
        hot = self.velocity_dominates
        style = "background:#ffb000;font-weight:bold;padding:0 4px" if hot else ""
        note = "velocity dominates" if hot else "gravity dominates"
        rows = [
            ("r*", "radius", "m/s²", ""),
            ("signed margin", "margin", "m/s²", ""),
            ("‖ẍ_vel‖", "x_vel_norm", "m/s²", ""),
            ("‖ẍ_grav‖", "x_grav_norm", "m/s²", ""),
            ("‖ẍ_vel‖/‖ẍ_grav‖", "ratio", note, style),
            (f"max along [{d}]", "directional", "m/s²", ""),
        ]
        body = "".join(
            f'<tr><td style="padding-right:8px">{html.escape(label)}</td>'
            f'<td id="dm-{key}" style="text-align:right;font-family:monospace;{css}">'
            f"{html.escape(t[key])}</td>"
            f'<td style="padding-left:6px;color:#666">{html.escape(unit)}</td></tr>'
            for label, key, unit, css in rows
        )
        return (
            f'<div id="dm-readouts" data-frame="{int(frame)}" '
            f'data-velocity-dominates="{str(hot).lower()}" '
            'style="font-size:0.85em;padding:0 8px">'
            f"<table>{body}</table>"
            f'<div style="color:#666;margin-top:4px">drawn at {scale:g} m per m/s² '
            f"(1 m of scene = {1 / scale:g} m/s²)</div></div>"
        )


@dataclass(frozen=True)
class Frame:
    """Everything the page shows at one state, in world coordinates (m).

    Attributes
    ----------
    analysis : CapabilityAnalysis
        ``dynmanip.analyze(robot, q, qd, direction=direction)``.
    arm : (k, 3) ndarray
        The joints and the end-effector, in chain order.
    link_poses : (v, 4, 4) ndarray
        World poses of the URDF visuals (empty without meshes).
    placement : Placement
        Where accelerations are drawn: at the end-effector, at the scale.
    polytope, ellipsoid, ellipsoid_gravity_only, ball : Mesh
        The acceleration polytope, the ellipsoids with gravity + velocity and
        with gravity only, and the ball of radius r* around zero acceleration.
    polytope_edges : (e, 2, 3) ndarray
    arrows : (2, 2, 3) ndarray
        x_grav from the end-effector, then x_vel from the tip of x_grav (so
        they add up to the bias x_vel + x_grav).
    direction_line : (1, 2, 3) ndarray
        From the end-effector to the best acceleration along the direction
        (zero length when the line misses the polytope).
    readouts : Readouts
    """

    analysis: CapabilityAnalysis
    arm: NDArray[np.float64]
    link_poses: NDArray[np.float64]
    placement: Placement
    polytope: Mesh
    polytope_edges: NDArray[np.float64]
    ellipsoid: Mesh
    ellipsoid_gravity_only: Mesh
    ball: Mesh
    arrows: NDArray[np.float64]
    direction_line: NDArray[np.float64]
    readouts: Readouts


class Explorer:
    """A robot with the controls the explorer's page gives it.

    Parameters
    ----------
    robot : Robot
        The arm (a :class:`~dynmanip.robot.Robot`; payload and gravity
        controls rebuild it with :meth:`with_payload` / :meth:`with_gravity`).
    trajectory : States, optional
        A recorded motion for the time slider.
    visual_links : sequence of str
        Frames whose world poses each Frame carries (the URDF visuals' links).
    visual_origins : (v, 4, 4) array_like, optional
        Pose of each visual in its link's frame.

    Attributes
    ----------
    base : Robot
        The robot as given.
    robot : Robot
        The robot at the current payload and gravity.
    planar : bool
        True for a 2-D task (drawn in its plane, seen head-on).
    presets : list of Preset
    trajectory : States or None
    """

    def __init__(
        self,
        robot,
        *,
        trajectory=None,
        visual_links=(),
        visual_origins: ArrayLike | None = None,
    ) -> None:
        if robot.m not in (2, 3) or any(is_angular(a) for a in robot.task_axes):
            raise ValueError(
                f"the explorer draws the polytope in space at the end-effector, so it takes two "
                f"or three linear task components; {robot.name} has "
                f"{','.join(robot.task_axes)} (use --axes with two or three of x, y, z)"
            )
        if trajectory is not None and trajectory.n != robot.n:
            raise ValueError(
                f"trajectory has {trajectory.n} joints, the robot {robot.name} has {robot.n}"
            )
        self.base = robot
        self.robot = robot
        self.trajectory = trajectory
        self.planar = robot.m == 2
        self.presets: list[Preset] = presets_for(robot)
        self.visual_links = tuple(visual_links)
        k = len(self.visual_links)
        origins = np.tile(np.eye(4), (k, 1, 1)) if visual_origins is None else visual_origins
        self.visual_origins = np.asarray(origins, dtype=float).reshape(k, 4, 4)
        self._variants: dict[tuple[float, float], object] = {}

    # ------------------------------------------------------------- controls
    @property
    def has_payload(self) -> bool:
        """Whether the payload control applies (planar chains carry a point payload)."""
        return isinstance(self.base, PlanarChain)

    @property
    def payload(self) -> float:
        return float(getattr(self.robot, "payload", 0.0))

    @property
    def gravity(self) -> float:
        return float(self.robot.gravity)

    def set_model(self, *, payload: float | None = None, gravity: float | None = None) -> None:
        """Rebuild the robot with another payload (kg) and/or gravity (m/s^2).

        Raises
        ------
        ValueError
            For a negative or non-finite value, or a payload on an arm that
            takes its inertias from a URDF.
        """
        payload = self.payload if payload is None else float(payload)
        gravity = self.gravity if gravity is None else float(gravity)
        if not (math.isfinite(payload) and payload >= 0):
            raise ValueError(f"payload must be a finite non-negative mass in kg, got {payload}")
        if not (math.isfinite(gravity) and gravity >= 0):
            raise ValueError(f"gravity must be finite and non-negative (m/s^2), got {gravity}")
        if payload and not self.has_payload:
            raise ValueError(f"payload applies to planar arms; {self.base.name} has a URDF")
        key = (payload, gravity)
        if key not in self._variants:
            robot = self.base
            if self.has_payload and payload != robot.payload:
                robot = robot.with_payload(payload)
            if gravity != robot.gravity:
                robot = robot.with_gravity(gravity)
            self._variants[key] = robot
        self.robot = self._variants[key]

    def q_ranges(self) -> NDArray[np.float64]:
        """Slider range of each joint position (n, 2): its limits, or [-pi, pi] without."""
        lo = np.asarray(self.base.q_min, float)
        hi = np.asarray(self.base.q_max, float)
        return np.column_stack(
            [np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi)]
        )

    def slider_q(self, q: ArrayLike) -> NDArray[np.float64]:
        """``q`` as the position sliders can show it: angles of unlimited joints wrapped into
        [-pi, pi), then clipped into the ranges."""
        q = np.asarray(q, dtype=float)
        r = self.q_ranges()
        free = ~np.isfinite(np.asarray(self.base.q_min, float))
        q = np.where(free, (q + np.pi) % (2 * np.pi) - np.pi, q)
        return np.clip(q, r[:, 0], r[:, 1])

    def default_speed(self) -> float:
        """Default +- range of the joint-velocity sliders (rad/s)."""
        return DEFAULT_SPEED["planar" if self.planar else "spatial"]

    def speed_for(self, qd: ArrayLike) -> float:
        """The speed range that shows ``qd``: the default, or the next nice number above."""
        top = float(np.max(np.abs(qd), initial=0.0))
        speed = self.default_speed()
        while speed < top:
            speed *= 2.0
        return speed

    def state_at(self, index: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(q, qd) of the trajectory's sample ``index`` (clipped into the recording)."""
        if self.trajectory is None:
            raise ValueError("no trajectory was given")
        i = int(np.clip(index, 0, len(self.trajectory) - 1))
        return self.trajectory.q[i].copy(), self.trajectory.qd[i].copy()

    def index_at(self, t: float) -> int:
        """The trajectory's sample nearest to time ``t`` (s)."""
        if self.trajectory is None:
            raise ValueError("no trajectory was given")
        times = self.trajectory.t
        return int(np.clip(np.searchsorted(times, t), 0, len(times) - 1))

    # ---------------------------------------------------------------- frames
    def default_scale(self, q: ArrayLike, qd: ArrayLike | None = None) -> float:
        """A drawing scale (m per m/s^2) at which the polytope spans about half the arm's
        length, rounded down to 1, 2 or 5 times a power of ten.

        The polytope is the one at (q, qd); with a trajectory, the median over
        up to 40 of its samples (at a kick the polytope is tens of times larger
        than elsewhere, and a scale set by it would shrink the others to dots).
        """
        arm = self.robot.link_points(q)
        length = float(np.linalg.norm(np.diff(arm, axis=0), axis=1).sum()) or 1.0
        if self.trajectory is not None:
            states = self.trajectory.at_most(40)
            extents = [
                float(np.abs(analyze(self.robot, a, b).polytope.vertices).max(initial=0.0))
                for a, b in zip(states.q, states.qd)
            ]
            extent = float(np.median(extents))
        else:
            extent = float(np.abs(analyze(self.robot, q, qd).polytope.vertices).max(initial=0.0))
        return nice_scale(0.5 * length / extent) if extent > 0 else 1.0

    def arm_extent(self, q: ArrayLike) -> NDArray[np.float64]:
        """Points the view should hold: the arm at ``q`` and, with a trajectory, along it."""
        pts = [self.robot.link_points(q)]
        if self.trajectory is not None:
            pts += [self.robot.link_points(a) for a in self.trajectory.at_most(40).q]
        return np.vstack(pts)

    def frame(
        self,
        q: ArrayLike,
        qd: ArrayLike | None = None,
        *,
        direction: ArrayLike | None = None,
        scale: float = 0.01,
    ) -> Frame:
        """Analyse the state (q, qd) and lay out what the page draws of it.

        Parameters
        ----------
        q, qd : (n,) array_like
            Joint positions (rad) and velocities (rad/s; zero by default).
        direction : (m,) array_like, optional
            Task direction for the directional capability (default: the
            first task axis).
        scale : float
            Drawing scale in m per m/s^2 (positive).

        Raises
        ------
        ValueError
            For a state or direction :func:`dynmanip.analyze` refuses, or a
            scale that is not positive.
        """
        if not (isinstance(scale, (int, float)) and math.isfinite(scale) and scale > 0):
            raise ValueError(f"scale must be a positive number of m per m/s^2, got {scale!r}")
        robot = self.robot
        d = np.eye(robot.m)[0] if direction is None else direction
        a = analyze(robot, q, qd, direction=d)
        q = a.terms.q
        arm = robot.link_points(q)
        origin = arm[-1]
        place = Placement.for_axes(origin, scale, robot.axes)
        P = a.polytope
        x_vel, x_grav = a.x_vel, a.x_grav
        arrows = np.stack(
            [
                [place.points(np.zeros_like(x_grav)), place.points(x_grav)],
                [place.points(x_grav), place.points(x_grav + x_vel)],
            ]
        )
        t = a.directional.max if a.directional is not None else None
        reach = 0.0 if t is None else max(t, 0.0)
        line = np.stack([[origin, place.points(reach * a.directional.direction)]])
        vel, grav = float(np.linalg.norm(x_vel)), float(np.linalg.norm(x_grav))
        ratio = vel / grav if grav > 0 else (math.inf if vel > 0 else math.nan)
        poses = np.zeros((0, 4, 4))
        if self.visual_links:
            poses = robot.frame_placements(q, self.visual_links) @ self.visual_origins
        return Frame(
            analysis=a,
            arm=arm,
            link_poses=poses,
            placement=place,
            polytope=polytope_mesh(P, place, lift=LAYERS["polytope"]),
            polytope_edges=polytope_edges(P, place, lift=LAYERS["polytope"]),
            ellipsoid=ellipsoid_mesh(a.ellipsoid, place, lift=LAYERS["ellipsoid"]),
            ellipsoid_gravity_only=ellipsoid_mesh(
                a.ellipsoid_gravity_only, place, lift=LAYERS["gravity"]
            ),
            ball=ball_mesh(a.radius, robot.m, place, lift=LAYERS["ball"]),
            arrows=arrows,
            direction_line=line,
            readouts=Readouts(
                radius=a.radius,
                margin=a.margin,
                x_vel_norm=vel,
                x_grav_norm=grav,
                ratio=ratio,
                directional=t,
                direction=a.directional.direction,
            ),
        )
