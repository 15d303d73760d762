"""Fixed-step forward simulation of a robot under a torque policy.

:func:`simulate` integrates Eq. (1), ``M(q) q_dd + C(q, qd) + G(q) = tau``, with
the classical fourth-order Runge-Kutta method at a fixed step ``dt``.  The
policy is sampled once per step and its torque is saturated at the robot's
limits and held constant over the step (zero-order hold), as a digital
controller would apply it.  Because the torque is constant within a step the
right-hand side is smooth there and RK4 keeps its fourth-order accuracy.

Actuator work is integrated with the same RK4 stages as the state,
``W_{k+1} = W_k + dt/6 tau_k . (k1 + 2 k2 + 2 k3 + k4)`` with ``k_i`` the
stage velocities, which (the torque being constant) is exactly
``tau_k . (q_{k+1} - q_k)``.  The energy balance ``E(t) - E(0) = W(t)`` then
holds to the integrator's accuracy, which :attr:`Trajectory.energy_error`
reports.  A robot with an actuator model (:mod:`dynmanip.actuators`) saturates
the torque at the box of its motors' torque-speed lines at each step's
velocity (a joint driven past the speed where its box closes gets its peak
braking torque), and its friction ``tau_f(qd)`` acts at every stage,
``q_dd = M^-1 (tau - tau_f - C - G)``; the (negative) work of friction is
integrated with the same stages (:attr:`Trajectory.friction_work`) and enters
the balance.  With zero torque the chiacchio3 arm with a 6.5 kg payload released
from the horizontal keeps its total energy to about 3e-7 of
:func:`energy_scale` over 4 s at the default ``dt = 1 ms`` (see the tests).

Forward dynamics and energies come from the robot
(:class:`~dynmanip.robot.SimulatedRobot`: pinocchio's ABA for a
:class:`~dynmanip.robot.Robot`); this module does not import pinocchio.  A
:class:`Trajectory` is a :class:`~dynmanip.states.States`, so every analysis
of a sequence of states takes it as it is.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import MAX_STEPS, check_number, check_steps, check_vector
from .robot import PlanarChain, actuators_of, torque_limits
from .states import States

__all__ = [
    "Trajectory",
    "TrajectoryAnalysis",
    "simulate",
    "analyze_trajectory",
    "energy_scale",
    "DEFAULT_DT",
    "MAX_STEPS",
]

DEFAULT_DT = 1e-3
"""Default integration (and control) step in s."""

Policy = Callable[[float, NDArray[np.float64], NDArray[np.float64]], ArrayLike]
"""A torque policy ``tau = policy(t, q, qd)``; its output is saturated by :func:`simulate`."""


@dataclass(frozen=True, kw_only=True)
class Trajectory(States):
    """A simulated movement sampled at every integration step (a :class:`~dynmanip.states.States`).

    Sample ``k`` is the state at ``t[k]`` together with the (saturated)
    torque the policy applies from ``t[k]`` to ``t[k + 1]``, and the
    accelerations that torque produces at that state.  The last sample's
    torque is what the policy would apply next; it is admissible like all
    others, so every logged acceleration is one the robot can produce.

    Attributes
    ----------
    t : (k,) ndarray
        Sample times in s, ``t[0] = 0``.
    q, qd : (k, n) ndarray
        Joint positions (rad) and velocities (rad/s).
    robot : str
        Name of the simulated robot.
    dt : float
        Step in s.
    tau : (k, n) ndarray
        Applied torque in N m, within ``[tau_min, tau_max]``.
    tau_command : (k, n) ndarray
        The policy's torque before saturation.
    qdd : (k, n) ndarray
        Joint accelerations ``M^-1 (tau - C - G)`` at each sample.
    x : (k, m) ndarray or None
        End-effector position (m); ``None`` when simulated with ``kinematics=False``.
    xdd : (k, m) ndarray or None
        Attained end-effector acceleration ``J qdd + jdot_qdot`` (Eq. 3), m/s^2;
        ``None`` when simulated with ``kinematics=False``.
    kinetic, potential : (k,) ndarray
        Kinetic and gravitational potential energy in J.
    work : (k,) ndarray
        Actuator work done since ``t = 0`` in J.
    tau_min, tau_max : (n,) ndarray
        The peak limits the torques were saturated at.
    tau_min_at, tau_max_at : (k, n) ndarray or None
        With motor torque-speed lines: the limits at each sample's velocity
        (which the torque was saturated at); None without.
    friction_work : (k,) ndarray or None
        With friction: the work friction has done since ``t = 0`` (<= 0), J.
    """

    robot: str
    dt: float
    tau: NDArray[np.float64]
    tau_command: NDArray[np.float64]
    qdd: NDArray[np.float64]
    x: NDArray[np.float64] | None
    xdd: NDArray[np.float64] | None
    kinetic: NDArray[np.float64]
    potential: NDArray[np.float64]
    work: NDArray[np.float64]
    tau_min: NDArray[np.float64]
    tau_max: NDArray[np.float64]
    tau_min_at: NDArray[np.float64] | None = None
    tau_max_at: NDArray[np.float64] | None = None
    friction_work: NDArray[np.float64] | None = None

    @property
    def total(self) -> NDArray[np.float64]:
        """Total mechanical energy kinetic + potential in J, shape (k,)."""
        return self.kinetic + self.potential

    @property
    def energy_error(self) -> NDArray[np.float64]:
        """Energy-balance residual ``E(t) - E(0) - W(t)`` in J, shape (k,); zero if exact."""
        total = self.total
        lost = 0.0 if self.friction_work is None else self.friction_work
        return total - total[0] - self.work - lost

    @property
    def saturated(self) -> NDArray[np.bool_]:
        """Where the policy's torque was clipped at a limit, shape (k, n)."""
        return self.tau_command != self.tau

    @property
    def at_limit(self) -> NDArray[np.bool_]:
        """Where the applied torque sits on a limit (to 1e-9 of its range), shape (k, n)."""
        lo = self.tau_min if self.tau_min_at is None else self.tau_min_at
        hi = self.tau_max if self.tau_max_at is None else self.tau_max_at
        tol = 1e-9 * (self.tau_max - self.tau_min)
        return (self.tau >= hi - tol) | (self.tau <= lo + tol)


def energy_scale(robot) -> float:
    """A natural energy scale of an arm under gravity in J.

    Twice the magnitude of the potential energy with every joint at zero
    (for a planar chain: the chain straight out horizontally has potential
    0, and ``2 |U(straight down)|`` is the potential range), or the largest
    of ``|U|`` at a few postures for general arms; at least 1 J.  Used to make
    energy drift relative.
    """
    n = robot.n
    if isinstance(robot, PlanarChain):
        down = np.zeros(n)
        down[0] = -math.pi / 2
        return max(1.0, 2.0 * abs(robot.potential_energy(down)))
    rng = np.random.default_rng(0)
    lo = np.where(np.isfinite(robot.q_min), robot.q_min, -math.pi)
    hi = np.where(np.isfinite(robot.q_max), robot.q_max, math.pi)
    values = [robot.potential_energy(rng.uniform(lo, hi)) for _ in range(16)]
    return max(1.0, float(np.ptp(values)))


def simulate(
    robot,
    policy: Policy,
    q0: ArrayLike,
    qd0: ArrayLike | None = None,
    *,
    duration: float,
    dt: float = DEFAULT_DT,
    kinematics: bool = True,
) -> Trajectory:
    """Simulate ``robot`` from ``(q0, qd0)`` under ``policy`` for ``duration`` seconds.

    Classical RK4 at the fixed step ``dt`` on ``q_dd = M^-1 (tau - C - G)``
    (Eq. 1), with the torque ``tau_k = clip(policy(t_k, q_k, qd_k), tau_min,
    tau_max)`` held over each step.  Actuator work is integrated with the
    same stages (see the module docstring), so ``E - E0 = W`` to the
    integrator's accuracy.

    Parameters
    ----------
    robot : Robot
    policy : callable
        ``policy(t, q, qd) -> (n,) torque`` in N m; saturated at the limits.
    q0 : (n,) array_like
        Initial joint positions in rad.
    qd0 : (n,) array_like, optional
        Initial joint velocities in rad/s; zero by default.
    duration : float
        Simulated time in s, positive.
    dt : float, default 1e-3
        Step in s, positive and not larger than ``duration``; at most
        :data:`MAX_STEPS` steps (``duration / dt``), whose logs are held in memory.
    kinematics : bool, default True
        Also log the end-effector position and attained acceleration (the
        learning loop turns this off to save time).

    Returns
    -------
    Trajectory
        ``round(duration / dt) + 1`` samples.

    Raises
    ------
    ValueError
        On bad arguments or when the policy returns a torque of the wrong
        shape or a non-finite torque.

    Examples
    --------
    >>> import numpy as np
    >>> from dynmanip.robot import chiacchio3
    >>> arm = chiacchio3(payload=6.5)
    >>> traj = simulate(arm, lambda t, q, qd: np.zeros(3), [0, 0, 0], duration=0.5)
    >>> len(traj), bool(abs(traj.energy_error).max() < 1e-6)
    (501, True)
    """
    n = robot.n
    q = check_vector("q0", q0, n).copy()
    qd = np.zeros(n) if qd0 is None else check_vector("qd0", qd0, n).copy()
    duration = check_number("duration", duration, positive=True, unit="s")
    dt = check_number("dt", dt, positive=True, unit="s")
    if dt > duration:
        raise ValueError(f"dt must not exceed duration, got dt={dt} > duration={duration}")
    steps = check_steps(duration, dt)  # at most MAX_STEPS (10^4 s at the default step)
    k = steps + 1
    lo, hi = torque_limits(robot)
    act = actuators_of(robot)
    lined, rubbing = act.has_motor_lines, act.has_friction

    def fd(q, qd, tau):
        """q_dd at a stage and the friction power tau_f . qd there (W; 0 without friction)."""
        if rubbing:
            tau_f = act.friction(qd)
            return robot.forward_dynamics(q, qd, tau - tau_f, check_input=False), float(tau_f @ qd)
        return robot.forward_dynamics(q, qd, tau, check_input=False), 0.0

    def energies(q, qd):
        return (
            robot.kinetic_energy(q, qd, check_input=False),
            robot.potential_energy(q, check_input=False),
        )

    t_log = np.arange(k) * dt
    q_log = np.empty((k, n))
    qd_log = np.empty((k, n))
    tau_log = np.empty((k, n))
    cmd_log = np.empty((k, n))
    qdd_log = np.empty((k, n))
    kin = np.empty(k)
    pot = np.empty(k)
    work = np.empty(k)
    lo_log = np.empty((k, n)) if lined else None
    hi_log = np.empty((k, n)) if lined else None
    lost_log = np.empty(k) if rubbing else None
    w = lost = 0.0
    half = 0.5 * dt
    sixth = dt / 6.0
    for i in range(k):
        t = float(t_log[i])
        cmd = _torque(policy, t, q, qd, n)
        if lined:
            lo_i, hi_i = _motor_box(act, qd, lo, hi)
            lo_log[i], hi_log[i] = lo_i, hi_i
            tau = np.minimum(np.maximum(cmd, lo_i), hi_i)
        else:
            tau = np.minimum(np.maximum(cmd, lo), hi)
        k1v, p1 = fd(q, qd, tau)
        q_log[i], qd_log[i], tau_log[i], cmd_log[i], qdd_log[i] = q, qd, tau, cmd, k1v
        kin[i], pot[i] = energies(q, qd)
        work[i] = w
        if rubbing:
            lost_log[i] = lost
        if i == steps:
            break
        v2 = qd + half * k1v
        k2v, p2 = fd(q + half * qd, v2, tau)
        v3 = qd + half * k2v
        k3v, p3 = fd(q + half * v2, v3, tau)
        v4 = qd + dt * k3v
        k4v, p4 = fd(q + dt * v3, v4, tau)
        dq = sixth * (qd + 2.0 * v2 + 2.0 * v3 + v4)
        w += float(tau @ dq)
        if rubbing:  # the same stages: dt/6 (P1 + 2 P2 + 2 P3 + P4), P = -tau_f . qd
            lost -= sixth * (p1 + 2.0 * p2 + 2.0 * p3 + p4)
        q = q + dq
        qd = qd + sixth * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
        if not math.isfinite(w + float(qd.sum())):  # NaN/inf propagate into both
            raise FloatingPointError(f"simulation diverged at t = {t + dt:.4f} s")

    x = xdd = None
    if kinematics:  # Eq. (3): the attained acceleration J qdd + J_dot qd
        terms = robot.batch_terms(q_log, qd_log, check_input=False)
        x = terms.x
        xdd = (terms.J @ qdd_log[:, :, None])[:, :, 0] + terms.jdot_qdot
    return Trajectory(
        robot=robot.name,
        dt=dt,
        t=t_log,
        q=q_log,
        qd=qd_log,
        tau=tau_log,
        tau_command=cmd_log,
        qdd=qdd_log,
        x=x,
        xdd=xdd,
        kinetic=kin,
        potential=pot,
        work=work,
        tau_min=lo,
        tau_max=hi,
        tau_min_at=lo_log,
        tau_max_at=hi_log,
        friction_work=lost_log,
    )


def _motor_box(act, qd, lo, hi):
    """The torque box of the motors at the velocity ``qd`` (n,); peak braking where it closed."""
    box_lo, box_hi = act.limits(qd[None], lo, hi, empty="brake")
    return box_lo[0], box_hi[0]


def _torque(policy: Policy, t: float, q, qd, n: int) -> NDArray[np.float64]:
    tau = np.asarray(policy(t, q, qd), dtype=float)
    if tau.shape != (n,):
        raise ValueError(f"policy must return a torque of shape ({n},), got shape {tau.shape}")
    if not math.isfinite(float(tau.sum())):
        raise ValueError(f"policy returned a non-finite torque at t = {t:g} s: {tau.tolist()}")
    return tau


@dataclass(frozen=True)
class TrajectoryAnalysis:
    """A posteriori capability analysis of a trajectory, one row per sample.

    Attributes
    ----------
    t : (k,) ndarray
        Sample times in s.
    x_vel, x_grav : (k, m) ndarray
        Velocity and gravity biases, Eqs. (6) and (7), m/s^2.
    radius : (k,) ndarray
        Acceleration radius r* of the polytope corrected for gravity and
        velocity (0 where zero acceleration is outside), m/s^2.
    xdd_margin : (k,) ndarray
        Signed distance of the attained acceleration to the polytope
        boundary (positive inside, negative outside), m/s^2.
    inside : (k,) ndarray of bool
        Whether the attained acceleration lies in that sample's polytope
        (within the polytope's tolerance).
    sigma_min_J : (k,) ndarray
        Smallest singular value of J (m/rad): zero at a kinematic singularity.
    sigma_min_JML : (k,) ndarray
        Smallest singular value of J M^-1 L (m/s^2): the thinnest direction
        of the polytope.
    polytopes : list of AccelerationPolytope
        The polytope at each sample.
    """

    t: NDArray[np.float64]
    x_vel: NDArray[np.float64]
    x_grav: NDArray[np.float64]
    radius: NDArray[np.float64]
    xdd_margin: NDArray[np.float64]
    inside: NDArray[np.bool_]
    sigma_min_J: NDArray[np.float64]
    sigma_min_JML: NDArray[np.float64]
    polytopes: list

    @property
    def x_bias(self) -> NDArray[np.float64]:
        """Total bias x_vel + x_grav, shape (k, m)."""
        return self.x_vel + self.x_grav


def analyze_trajectory(robot, traj: Trajectory) -> TrajectoryAnalysis:
    """The acceleration polytope, biases and r* at every sample of ``traj``.

    At each sample the polytope of Eq. (12) is built at that state (corrected
    for gravity and velocity) and the attained acceleration ``traj.xdd`` is
    located in it: since the logged torques are admissible, it must lie
    inside.  One batched analysis over all samples.

    Parameters
    ----------
    robot : RobotModel
        The robot that was simulated.
    traj : Trajectory
        Simulated with ``kinematics=True``.

    Returns
    -------
    TrajectoryAnalysis
    """
    from .analysis import analyze_terms_batch
    from .capability import AccelerationPolytope, margin_batch

    if traj.xdd is None:
        raise ValueError("traj has no attained accelerations; simulate with kinematics=True")
    if traj.robot != robot.name or traj.q.shape[1] != robot.n:
        raise ValueError(f"traj was simulated with {traj.robot!r}, not {robot.name!r}")
    terms = robot.batch_terms(traj.q, traj.qd)
    res = analyze_terms_batch(
        terms,
        tau_min=robot.tau_min,
        tau_max=robot.tau_max,
        robot=robot.name,
        polytopes=True,
        actuators=actuators_of(robot),
    )
    P = res.polytopes
    gaps = P.offsets - (P.normals @ traj.xdd[:, :, None])[:, :, 0]
    inside = np.fmin.reduce(gaps + P.tolerance[:, None], axis=1, initial=np.inf) >= 0.0
    return TrajectoryAnalysis(
        t=traj.t.copy(),
        x_vel=res.x_vel,
        x_grav=res.x_grav,
        radius=res.radius,
        xdd_margin=margin_batch(P, traj.xdd),
        inside=inside,
        sigma_min_J=np.linalg.svd(terms.J, compute_uv=False)[:, -1],
        sigma_min_JML=res.ellipsoid_radii[:, -1],
        polytopes=[P.item(i, AccelerationPolytope) for i in range(len(P))],
    )
