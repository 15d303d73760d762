"""The weightlifting task of case study C: its robot, success criterion and cost.

The task (:class:`LiftTask`): raise a planar arm with a payload from the
straight-down, stable equilibrium ``q = [-pi/2, 0, 0]`` to the straight-up,
unstable equilibrium ``q = [pi/2, 0, 0]`` and hold it there, with a
:class:`~dynmanip.lift.SwitchingPDPolicy` whose torques saturate at the
actuator limits.

Success criterion (:func:`lift_success`)
    During the last ``hold`` seconds of the episode (1 s of a 5 s episode by
    default) every joint stays within ``angle_tol`` (3 degrees) of upright,
    angles compared modulo 2 pi, and every joint speed stays below
    ``speed_tol`` (0.2 rad/s).

Cost (:func:`lift_cost`), lower is better
    ``approach_weight * min_t log(1 + h(t)) + hold_weight * mean_hold log(1 + h(t))``
    with ``h = |e / angle_tol|^2 + |qd / speed_tol|^2`` the squared distance, in
    units of the tolerances, from holding upright (``h <= 1`` over the hold
    window implies success).  The first term is how close to the upright
    *state* the arm ever comes: it depends only on the swing up to its closest
    approach, not on the chaotic fall of a missed catch, so it is a much
    smoother function of the policy than anything measured at the episode's
    end; a caught payload stays close, so its minimum is near 0.  The second
    term shapes the final, precise hold.  A lift held exactly upright costs 0.
    Optional terms (0 by default): ``energy_weight * mean_t^w d(t) +
    peak_weight * min_t d(t)`` with ``d = (U_up - U(q)) / (U_up - U_down)`` the
    potential energy still missing (the cost used before; its t-weighted mean
    rewards being up at the end) and ``time_weight * t_upright / duration``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from .._validation import check_number
from ..robot import PlanarChain, wrap_angle
from ..simulation import DEFAULT_DT, Trajectory, simulate
from ._control import SwitchingPDPolicy

__all__ = [
    "LiftTask",
    "StaticLimits",
    "SuccessReport",
    "hold_decay_rate",
    "holding_gains",
    "initial_policy",
    "lift_cost",
    "lift_success",
    "payload_curriculum",
    "rollout",
    "static_limits",
    "upright_stiffness",
    "with_payload",
]


@dataclass(frozen=True)
class LiftTask:
    """The weightlifting task: from hanging straight down to straight up, and hold.

    Attributes
    ----------
    robot : Robot
        A planar chain (its joint 1 is the base joint; ``q = 0`` is horizontal).
    duration : float
        Episode length in s.
    dt : float
        Integration and control step in s.
    hold : float
        Length of the final window in which the criterion must hold, s.
    angle_tol : float
        Largest joint-angle error from upright in the hold window, rad.
    speed_tol : float
        Largest joint speed in the hold window, rad/s.
    hold_weight : float
        Weight of the hold-window term of the cost.
    peak_weight : float
        Weight of the smallest potential deficit reached (rewards near-miss swings); 0 by
        default (it was 1 with ``energy_weight`` 1, the cost before the approach term).
    approach_weight : float
        Weight of ``min_t log(1 + h(t))`` over the whole episode (rewards passing close to
        the upright state, slowly); 1 by default, the main term of the cost.
    time_weight : float
        Weight of the time from which the arm stays upright, as a share of the episode
        (the whole episode for a lift that does not get there): favours a faster lift; 0
        by default.
    energy_weight : float
        Weight of the t-weighted mean potential deficit ``mean_t^w d(t)``; 0 by default.
    approach_time_weight : float
        The approach term is ``min_t [log(1 + h(t)) + approach_time_weight * t / duration]``:
        an earlier approach is a little better (0.5 by default: arriving 1 s earlier in a
        5 s episode is worth a 10% smaller distance ``1 + h``), which favours a faster
        lift and leaves the second phase time to settle before the hold window.
    hold_rate : float
        Slowest decay rate, 1/s, that the search accepts for the second phase's hold,
        linearized at upright (:func:`hold_decay_rate`); 2 /s by default, so that an
        error of 20 deg decays below 3 deg within a second.  Not part of the cost of a
        trajectory: :func:`~dynmanip.lift.policy_search` adds a penalty for slower gains.
    """

    robot: object
    duration: float = 5.0
    dt: float = DEFAULT_DT
    hold: float = 1.0
    angle_tol: float = math.radians(3.0)
    speed_tol: float = 0.2
    hold_weight: float = 0.1
    peak_weight: float = 0.0
    approach_weight: float = 1.0
    time_weight: float = 0.0
    energy_weight: float = 0.0
    approach_time_weight: float = 0.5
    hold_rate: float = 2.0

    def __post_init__(self) -> None:
        if not isinstance(self.robot, PlanarChain):
            raise ValueError("the lift task needs a planar chain (e.g. chiacchio3)")
        for name in ("duration", "dt", "hold", "angle_tol", "speed_tol"):
            check_number(name, getattr(self, name), positive=True)
        for name in ("approach_time_weight", "hold_rate"):
            check_number(name, getattr(self, name), minimum=0)
        if self.hold > self.duration:
            raise ValueError(f"hold ({self.hold} s) must not exceed duration ({self.duration} s)")

    @property
    def q_start(self) -> NDArray[np.float64]:
        """Straight down, ``[-pi/2, 0, ..., 0]``."""
        q = np.zeros(self.robot.n)
        q[0] = -math.pi / 2
        return q

    @property
    def q_goal(self) -> NDArray[np.float64]:
        """Straight up, ``[pi/2, 0, ..., 0]``."""
        q = np.zeros(self.robot.n)
        q[0] = math.pi / 2
        return q

    def describe(self) -> dict:
        """The task and its success criterion as JSON-ready values."""
        return {
            "robot": self.robot.name,
            "payload_kg": self.robot.payload,
            "q_start": self.q_start.tolist(),
            "q_goal": self.q_goal.tolist(),
            "duration_s": self.duration,
            "dt_s": self.dt,
            "success": (
                f"during the last {self.hold:g} s every joint within "
                f"{math.degrees(self.angle_tol):g} deg of q_goal (mod 2 pi) and every joint "
                f"speed below {self.speed_tol:g} rad/s"
            ),
            "hold_s": self.hold,
            "angle_tol_rad": self.angle_tol,
            "speed_tol_rad_s": self.speed_tol,
            "cost": self._cost_formula(),
        }

    def _cost_formula(self) -> str:
        h = "h = |e/angle_tol|^2 + |qd/speed_tol|^2"
        terms = [
            (
                self.approach_weight,
                f"min_t [log(1 + h(t)) + {self.approach_time_weight:g} t/duration]"
                if self.approach_time_weight
                else "min_t log(1 + h(t))",
            ),
            (self.hold_weight, "mean_hold log(1 + h)"),
            (self.energy_weight, "mean_t(t d)/mean_t(t)"),
            (self.peak_weight, "min_t d"),
            (self.time_weight, "t_upright/duration"),
        ]
        text = " + ".join(f"{w:g} * {term}" for w, term in terms if w) or "0"
        if self.energy_weight or self.peak_weight:
            h += ", d = (U_up - U)/(U_up - U_down)"
        return f"{text}, {h}"


@dataclass(frozen=True)
class SuccessReport:
    """Whether a trajectory meets the task's success criterion.

    Attributes
    ----------
    success : bool
    max_angle_error : float
        Largest |joint error from upright| in the hold window, rad.
    max_speed : float
        Largest |joint speed| in the hold window, rad/s.
    time_upright : float or None
        Earliest time from which the criterion holds to the episode end, s
        (``None`` if it does not hold at the final sample).
    """

    success: bool
    max_angle_error: float
    max_speed: float
    time_upright: float | None


def _hold_window(t: NDArray[np.float64], task: LiftTask) -> NDArray[np.bool_]:
    return t >= t[-1] - task.hold - 1e-9


def success_batch(
    t: NDArray[np.float64], q: NDArray[np.float64], qd: NDArray[np.float64], task: LiftTask
) -> tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.float64]]:
    """The success criterion of ``p`` trajectories at once (the kernel of :func:`lift_success`).

    Parameters
    ----------
    t : (k,) ndarray
        Sample times in s.
    q, qd : (p, k, n) ndarray
        Joint positions and velocities.
    task : LiftTask

    Returns
    -------
    success : (p,) ndarray of bool
    max_angle_error, max_speed : (p,) ndarray
        Largest |joint error from upright| (rad) and |joint speed| (rad/s) in the hold window.
    """
    window = _hold_window(t, task)
    e = np.abs(wrap_angle(q[:, window] - task.q_goal)).max(axis=(1, 2))
    v = np.abs(qd[:, window]).max(axis=(1, 2))
    with np.errstate(invalid="ignore"):  # a diverged rollout (NaN) is no success
        ok = (e <= task.angle_tol) & (v <= task.speed_tol)
    return ok, e, v


def upright_index(q: NDArray[np.float64], qd: NDArray[np.float64], task: LiftTask) -> NDArray:
    """First sample from which every later sample is within the tolerances, shape (p,).

    ``q`` and ``qd`` are (p, k, n); ``k`` where the last sample is not within them.
    """
    with np.errstate(invalid="ignore"):
        within = (np.abs(wrap_angle(q - task.q_goal)).max(axis=2) <= task.angle_tol) & (
            np.abs(qd).max(axis=2) <= task.speed_tol
        )
    k = within.shape[1]
    last_bad = k - 1 - np.argmax(~within[:, ::-1], axis=1)
    return np.where(within.all(axis=1), 0, np.where(within[:, -1], last_bad + 1, k))


def lift_success(traj: Trajectory, task: LiftTask) -> SuccessReport:
    """Check the success criterion on a trajectory (see the module docstring)."""
    ok, max_e, max_v = success_batch(traj.t, traj.q[None], traj.qd[None], task)
    first = int(upright_index(traj.q[None], traj.qd[None], task)[0])
    time_upright = float(traj.t[first]) if first < len(traj.t) else None
    return SuccessReport(bool(ok[0]), float(max_e[0]), float(max_v[0]), time_upright)


def _hold_distance(q, qd, task: LiftTask) -> NDArray[np.float64]:
    """Squared distance from holding upright at each sample, in units of the tolerances.

    ``q``, ``qd`` (p, k, n) -> (p, k): ``sum (wrap(q - q_goal) / angle_tol)^2 +
    sum (qd / speed_tol)^2``.
    """
    e = wrap_angle(q - task.q_goal)
    h = np.sum((e / task.angle_tol) ** 2, axis=2)
    h += np.sum((qd / task.speed_tol) ** 2, axis=2)
    return h


def cost_batch(
    t: NDArray[np.float64],
    q: NDArray[np.float64],
    qd: NDArray[np.float64],
    potential: NDArray[np.float64],
    task: LiftTask,
) -> NDArray[np.float64]:
    """The cost of ``p`` trajectories at once (the kernel of :func:`lift_cost`), shape (p,).

    ``t`` is (k,), ``q`` and ``qd`` are (p, k, n), ``potential`` is (p, k) in J.  A
    diverged rollout (not finite) costs ``inf``.
    """
    robot = task.robot
    u_up = robot.potential_energy(task.q_goal)
    u_down = robot.potential_energy(task.q_start)
    deficit = (u_up - potential) / (u_up - u_down)
    window = _hold_window(t, task)
    h = _hold_distance(q[:, window], qd[:, window], task)
    w = t / t.sum() if t[-1] > 0 else np.full(len(t), 1.0 / len(t))
    with np.errstate(invalid="ignore", over="ignore"):
        cost = task.hold_weight * np.log1p(h).mean(axis=1)
        if task.approach_weight:
            # How close to holding upright the arm ever comes: set by the swing up to its
            # closest approach, not by the chaotic fall after a missed catch.
            approach = np.log1p(_hold_distance(q, qd, task))
            if task.approach_time_weight:
                approach = approach + task.approach_time_weight * (t / task.duration)
            cost += task.approach_weight * approach.min(axis=1)
        if task.energy_weight:
            # Later samples weigh more (weight proportional to t): a back-swing costs
            # little, a partial lift that stalls costs a lot.
            cost += task.energy_weight * (deficit @ w)
        if task.peak_weight:
            cost += task.peak_weight * deficit.min(axis=1)
        if task.time_weight:
            # The faster lift is the better one: the time from which the arm stays upright
            # (the episode's end for one that does not get there), as a share of the episode.
            first = upright_index(q, qd, task)
            t_up = np.append(t, t[-1])[first]
            cost += task.time_weight * t_up / t[-1]
    return np.where(np.isfinite(cost), cost, np.inf)


def lift_cost(traj: Trajectory, task: LiftTask) -> float:
    """The shaping cost of a trajectory (see the module docstring); lower is better."""
    return float(cost_batch(traj.t, traj.q[None], traj.qd[None], traj.potential[None], task)[0])


def rollout(policy: SwitchingPDPolicy, task: LiftTask, *, kinematics: bool = True) -> Trajectory:
    """Simulate ``policy`` on the task from straight down at rest."""
    return simulate(
        task.robot,
        policy,
        task.q_start,
        duration=task.duration,
        dt=task.dt,
        kinematics=kinematics,
    )


def upright_stiffness(task: LiftTask) -> NDArray[np.float64]:
    """The gravity stiffness ``K_g = dG/dq`` at the goal posture, shape (n, n), N m/rad.

    At the upright equilibrium gravity destabilizes: a PD law with diagonal
    ``Kp`` holds it (for any ``Kd > 0``) when ``Kp + K_g`` is positive definite,
    the Hessian of gravity plus spring potential being positive there.
    """
    robot, q = task.robot, task.q_goal
    h = 1e-6
    cols = [
        (robot.gravity_torque(q + h * e) - robot.gravity_torque(q - h * e)) / (2 * h)
        for e in np.eye(robot.n)
    ]
    K = np.array(cols).T
    return 0.5 * (K + K.T)


def hold_decay_rate(
    task: LiftTask, kp: NDArray[np.float64], kd: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Slowest decay rate of the PD hold at upright, linearized and unsaturated, shape (p,).

    ``kp``, ``kd`` are (p, n) diagonal gains; the rate is ``-max Re(eig(A))`` of
    ``A = [[0, I], [-M^-1 (Kp + K_g), -M^-1 Kd]]`` in 1/s (negative: unstable).  A
    slow rate is a catch that settles too slowly for the hold window: a search under
    no such bound found gains whose slowest rate was 0.76 /s, which took 2 s to creep
    from 22 deg to 3 deg.
    """
    kp, kd = np.atleast_2d(kp), np.atleast_2d(kd)
    n = task.robot.n
    Minv = np.linalg.inv(task.robot.mass_matrix(task.q_goal))
    Kg = upright_stiffness(task)
    p = kp.shape[0]
    A = np.zeros((p, 2 * n, 2 * n))
    A[:, :n, n:] = np.eye(n)
    A[:, n:, :n] = -Minv @ (kp[:, :, None] * np.eye(n) + Kg)
    A[:, n:, n:] = -Minv * kd[:, None, :]
    return -np.linalg.eigvals(A).real.max(axis=1)


def holding_gains(task: LiftTask, margin: float = 1.1) -> NDArray[np.float64]:
    """A floor for the diagonal proportional gains that hold the upright, shape (n,).

    ``kp_j = -margin * K_g[j, j]``: ``diag(kp) + K_g`` can only be positive
    definite if each of its diagonal entries is positive, so a second phase
    with a smaller gain on some joint cannot hold the payload up.  (The
    condition is necessary, not sufficient: the search still has to find
    gains that hold.)  The search keeps ``kp2`` above this floor.
    """
    return margin * np.maximum(-np.diag(upright_stiffness(task)), 0.0)


@dataclass(frozen=True)
class StaticLimits:
    """What the torque limits allow statically, for the lift's failure messages.

    Attributes
    ----------
    base_torque_horizontal : float
        Torque joint 1 needs to hold the stretched arm horizontal, N m.
    base_limit : float
        Joint 1's torque limit, N m.
    top_tilt_deg : float
        Largest tilt of the last link from vertical (the other links upright) at which
        the last joint can still hold it and the payload, deg (90: any tilt).
    top_limit : float
        The last joint's torque limit, N m.
    """

    base_torque_horizontal: float
    base_limit: float
    top_tilt_deg: float
    top_limit: float

    def describe(self) -> str:
        return (
            f"joint 1 needs {self.base_torque_horizontal:.0f} N m to hold the arm horizontal "
            f"(limit {self.base_limit:g} N m), and the last joint ({self.top_limit:g} N m) can "
            f"hold the top link only within {self.top_tilt_deg:.1f} deg of vertical"
        )


def static_limits(task: LiftTask) -> StaticLimits:
    """The static torques that make a lift hard (see :class:`StaticLimits`)."""
    robot = task.robot
    n = robot.n
    horizontal = np.zeros(n)
    base = float(abs(robot.gravity_torque(horizontal)[0]))
    # The last link's gravity torque about its joint at tilt a is g b_n sin(a), b_n its lever.
    lever = robot.masses[-1] * robot.lengths[-1] / 2 + robot.payload * robot.lengths[-1]
    top = float(robot.tau_limits[-1])
    ratio = top / (robot.gravity * lever) if lever > 0 else math.inf
    tilt = 90.0 if ratio >= 1 else math.degrees(math.asin(ratio))
    return StaticLimits(base, float(robot.tau_limits[0]), tilt, top)


def initial_policy(task: LiftTask) -> SwitchingPDPolicy:
    """The crude starting point of the search ("imitation" in [12]).

    Phase 1 swings the arm back (joint 1 clockwise, distal joints folded)
    for half a second; phase 2 drives every joint to upright with stiff
    gains.  On its own this fails: the swing is too weak.
    """
    n = task.robot.n
    L = task.robot.tau_limits
    back = np.full(n, 1.0)
    back[0] = -math.pi / 2 - 0.8
    return SwitchingPDPolicy(
        q_ref1=back,
        kp1=L * 2.0,
        kd1=L * 0.3,
        q_ref2=task.q_goal,
        kp2=np.maximum(L * 10.0, 1.2 * holding_gains(task)),
        kd2=L * 2.0,
        t_switch=0.5,
        wrap=False,
    )


def with_payload(task: LiftTask, payload: float) -> LiftTask:
    """The same task for the same arm carrying another payload (kg)."""
    return replace(task, robot=task.robot.with_payload(payload))


def payload_curriculum(payload: float, step: float = 0.5) -> tuple[float, ...]:
    """Intermediate payloads for :func:`policy_search`: 0.5, 1, 1.5, ... kg below ``payload``.

    The starting policy (:func:`initial_policy`) lifts the arm with payloads up
    to about 0.5 kg; each stage makes the swing a little harder, and the search
    starts each from the last stage's successful policy.
    """
    if payload <= step:
        return ()
    return tuple(float(p) for p in np.arange(step, payload - 0.25 * step, step))
