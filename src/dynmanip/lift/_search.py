"""Direct policy search for the weightlifting task of case study C.

The task (:class:`LiftTask`): raise a planar arm with a payload from the
straight-down, stable equilibrium ``q = [-pi/2, 0, 0]`` to the straight-up,
unstable equilibrium ``q = [pi/2, 0, 0]`` and hold it there, with a
:class:`~dynmanip.control.SwitchingPDPolicy` whose torques saturate at the
actuator limits.

Success criterion (:func:`lift_success`)
    During the last ``hold`` seconds of the episode (1 s of a 5 s episode by
    default) every joint stays within ``angle_tol`` (5 degrees) of upright,
    angles compared modulo 2 pi, and every joint speed stays below
    ``speed_tol`` (0.2 rad/s).

Cost (:func:`lift_cost`), lower is better
    ``mean_t^w d(t) + peak_weight * min_t d(t) + hold_weight * mean_hold log(1 + h(t))``
    where ``d = (U_up - U(q)) / (U_up - U_down)`` is the potential energy
    still missing, normalized to [0, 1] (its mean, weighted by t, rewards
    being up at the end and staying there; its minimum rewards swings that
    come close), and
    ``h = |e / angle_tol|^2 + |qd / speed_tol|^2`` over the hold window
    measures how far the end of the episode is from meeting the criterion
    (it shapes the final, precise part of the task; ``h <= 1`` everywhere
    implies success).  A lift held exactly upright costs 0.

Search (:func:`policy_search`)
    ``method="cmaes"`` (default): a compact CMA-ES (Hansen's
    (mu/mu_w, lambda) evolution strategy with covariance adaptation) over a
    normalized parameter vector, restarted around the best policy so far
    with half the initial step when it stalls.  ``method="random"``: the
    random search of Rosenstein & Barto (IJCAI 2001), here batched as a
    (1 + lambda) search: each generation perturbs the best policy so far with
    isotropic Gaussian noise whose step decays geometrically, and keeps the
    best perturbation if it lowers the cost.  Both are seeded and evaluate
    each generation's rollouts in parallel when ``workers > 1`` (a
    :class:`concurrent.futures.ProcessPoolExecutor`; robots pickle).
    Optionally the search runs through a payload curriculum
    (:func:`payload_curriculum`), moving to a heavier payload whenever a
    policy lifts the current one.

Normalized parameters (:class:`PolicyEncoding`)
    Reference postures in rad as they are; gains as ``k = L_j 10^z`` (``L_j``
    the joint's torque half-range, so z = 0 is "full torque at 1 rad error"
    or "at 1 rad/s"), clipped to ``-1.5 <= z <= 1.7`` (proportional) or
    ``<= 1.0`` (derivative, see :data:`KD_LOG_MAX`); the second phase's
    proportional gains are kept above :func:`holding_gains`, without which it
    cannot hold the payload up; the switch time in s, clipped to
    ``[0, duration]``.  The learned policies use raw (not wrapped) position
    errors, so the reference of the base joint also says which way round the
    arm swings: a back-swing to ``q1 < -pi/2`` followed by ``q_ref2[0] = pi/2``
    swings forward through the bottom and up the other side.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import check_vector
from .control import SwitchingPDPolicy
from .simulation import DEFAULT_DT, Trajectory, simulate

__all__ = [
    "LiftTask",
    "SuccessReport",
    "PolicyEncoding",
    "SearchResult",
    "lift_cost",
    "lift_success",
    "rollout",
    "policy_search",
    "initial_policy",
    "payload_curriculum",
    "with_payload",
    "holding_gains",
    "upright_stiffness",
    "wrap_angle",
    "METHODS",
]

METHODS = ("cmaes", "random")
"""Search methods accepted by :func:`policy_search`."""

BOUND_PENALTY = 1.0
"""Cost added per squared normalized unit a CMA-ES sample lies outside the parameter box."""

GAIN_LOG_MIN = -1.5
KP_LOG_MAX = 1.7
KD_LOG_MAX = 1.0
"""Gains are searched as ``L_j 10^z`` with ``GAIN_LOG_MIN <= z <= K*_LOG_MAX``.

The derivative gains stop at ``10 L_j`` so that the sampled PD loop stays
stable at ``dt = 1 ms`` (``K_d dt (M^-1)_jj < 2`` for the 6.5 kg payload);
stiffer derivative gains would only make the torque chatter between its
limits at the control rate."""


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
        Weight of the smallest potential deficit reached (rewards near-miss swings).
    """

    robot: object
    duration: float = 5.0
    dt: float = DEFAULT_DT
    hold: float = 1.0
    angle_tol: float = math.radians(5.0)
    speed_tol: float = 0.2
    hold_weight: float = 0.1
    peak_weight: float = 1.0

    def __post_init__(self) -> None:
        if not getattr(self.robot, "planar", False):
            raise ValueError("the lift task needs a planar chain (e.g. chiacchio3)")
        for name in ("duration", "dt", "hold", "angle_tol", "speed_tol"):
            v = float(getattr(self, name))
            if not math.isfinite(v) or v <= 0:
                raise ValueError(f"{name} must be a positive finite number, got {v!r}")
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
            "payload_kg": float(getattr(self.robot, "payload", 0.0)),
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
            "cost": (
                "mean_t(t d)/mean_t(t) + "
                f"{self.peak_weight:g} * min_t d + "
                f"{self.hold_weight:g} * mean_hold log(1 + |e/angle_tol|^2 + |qd/speed_tol|^2), "
                "d = (U_up - U)/(U_up - U_down)"
            ),
        }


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


def wrap_angle(a: ArrayLike) -> NDArray[np.float64]:
    """Angles wrapped to [-pi, pi)."""
    return (np.asarray(a, dtype=float) + math.pi) % (2 * math.pi) - math.pi


def _errors(traj: Trajectory, task: LiftTask) -> tuple[NDArray, NDArray]:
    return wrap_angle(traj.q - task.q_goal), traj.qd


def lift_success(traj: Trajectory, task: LiftTask) -> SuccessReport:
    """Check the success criterion on a trajectory (see the module docstring)."""
    e, qd = _errors(traj, task)
    window = traj.t >= traj.t[-1] - task.hold - 1e-9
    max_e = float(np.abs(e[window]).max())
    max_v = float(np.abs(qd[window]).max())
    ok_each = (np.abs(e).max(axis=1) <= task.angle_tol) & (np.abs(qd).max(axis=1) <= task.speed_tol)
    time_upright = None
    if ok_each[-1]:
        bad = np.flatnonzero(~ok_each)
        first = 0 if bad.size == 0 else int(bad[-1]) + 1
        time_upright = float(traj.t[first])
    success = max_e <= task.angle_tol and max_v <= task.speed_tol
    return SuccessReport(success, max_e, max_v, time_upright)


def lift_cost(traj: Trajectory, task: LiftTask) -> float:
    """The shaping cost of a trajectory (see the module docstring); lower is better."""
    robot = task.robot
    u_up = robot.potential_energy(task.q_goal)
    u_down = robot.potential_energy(task.q_start)
    deficit = (u_up - traj.potential) / (u_up - u_down)
    e, qd = _errors(traj, task)
    window = traj.t >= traj.t[-1] - task.hold - 1e-9
    h = np.sum((e[window] / task.angle_tol) ** 2, axis=1)
    h += np.sum((qd[window] / task.speed_tol) ** 2, axis=1)
    # Later samples weigh more (weight proportional to t): where the arm is at the end
    # matters more than how it got there, so a back-swing costs little and a partial
    # lift that stalls costs a lot.
    w = traj.t / traj.t.sum() if traj.t[-1] > 0 else np.full(len(traj.t), 1.0 / len(traj.t))
    peak = task.peak_weight * float(deficit.min())
    return float(w @ deficit + peak + task.hold_weight * np.log1p(h).mean())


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


@dataclass(frozen=True)
class PolicyEncoding:
    """Maps a normalized search vector ``z`` (length ``6 n + 1``) to a policy.

    See the module docstring for the scaling.
    """

    tau_limits: NDArray[np.float64]
    duration: float
    kp2_min: NDArray[np.float64] | None = None

    @classmethod
    def for_task(cls, task: LiftTask) -> PolicyEncoding:
        """The encoding used for ``task``, with :func:`holding_gains` as the floor of ``kp2``."""
        return cls(
            np.asarray(task.robot.tau_limits, dtype=float), task.duration, holding_gains(task)
        )

    @property
    def n(self) -> int:
        return int(self.tau_limits.size)

    @property
    def _kp2_log_min(self) -> NDArray[np.float64]:
        if self.kp2_min is None:
            return np.full(self.n, GAIN_LOG_MIN)
        return np.clip(np.log10(self.kp2_min / self.tau_limits), GAIN_LOG_MIN, KP_LOG_MAX)

    @property
    def size(self) -> int:
        return 6 * self.n + 1

    def clip(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        n = self.n
        z = np.array(z, dtype=float)
        bounds = (
            (1, GAIN_LOG_MIN, KP_LOG_MAX),
            (2, GAIN_LOG_MIN, KD_LOG_MAX),
            (4, self._kp2_log_min, KP_LOG_MAX),
            (5, GAIN_LOG_MIN, KD_LOG_MAX),
        )
        for block, lower, upper in bounds:
            sl = slice(block * n, (block + 1) * n)
            z[sl] = np.clip(z[sl], lower, upper)
        z[-1] = np.clip(z[-1], 0.0, self.duration)
        return z

    def decode(self, z: ArrayLike) -> SwitchingPDPolicy:
        z = self.clip(check_vector("z", z, self.size))
        n, L = self.n, self.tau_limits
        b = [z[i * n : (i + 1) * n] for i in range(6)]
        return SwitchingPDPolicy(
            wrap=False,
            q_ref1=b[0],
            kp1=L * 10.0 ** b[1],
            kd1=L * 10.0 ** b[2],
            q_ref2=b[3],
            kp2=L * 10.0 ** b[4],
            kd2=L * 10.0 ** b[5],
            t_switch=float(z[-1]),
        )

    def encode(self, policy: SwitchingPDPolicy) -> NDArray[np.float64]:
        L = self.tau_limits

        def lg(k):
            return np.log10(np.maximum(k, 1e-12) / L)

        z = np.concatenate(
            [
                policy.q_ref1,
                lg(policy.kp1),
                lg(policy.kd1),
                policy.q_ref2,
                lg(policy.kp2),
                lg(policy.kd2),
                [policy.t_switch],
            ]
        )
        return self.clip(z)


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


def holding_gains(task: LiftTask, margin: float = 1.1) -> NDArray[np.float64]:
    """A floor for the diagonal proportional gains that hold the upright, shape (n,).

    ``kp_j = -margin * K_g[j, j]``: ``diag(kp) + K_g`` can only be positive
    definite if each of its diagonal entries is positive, so a second phase
    with a smaller gain on some joint cannot hold the payload up.  (The
    condition is necessary, not sufficient: the search still has to find
    gains that hold.)  The search keeps ``kp2`` above this floor.
    """
    return margin * np.maximum(-np.diag(upright_stiffness(task)), 0.0)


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


@dataclass(frozen=True)
class SearchResult:
    """The outcome of :func:`policy_search`.

    Attributes
    ----------
    policy : SwitchingPDPolicy
        Best policy found for the task's own payload.
    cost : float
        Its cost on the task.
    success : SuccessReport
        The success check of its rollout on the task.
    history : (g,) ndarray
        Best cost so far (at that generation's payload) after each generation.
    stage_payloads : (g,) ndarray
        Payload (kg) each generation was evaluated at.
    evaluations : int
        Rollouts run (the search budget spent).
    method : str
    seed : int
    wall_time : float
        Seconds spent.
    restarts : int
        CMA-ES restarts (0 for the random search).
    curriculum : tuple of float
        The payloads of the stages, ending with the task's.
    first_success : int or None
        Rollouts spent when a policy first met the criterion at the task's payload.
    """

    policy: SwitchingPDPolicy
    cost: float
    success: SuccessReport
    history: NDArray[np.float64]
    stage_payloads: NDArray[np.float64]
    evaluations: int
    method: str
    seed: int
    wall_time: float
    restarts: int
    curriculum: tuple
    first_success: int | None


def with_payload(task: LiftTask, payload: float) -> LiftTask:
    """The same task for the same arm carrying another payload (kg)."""
    from dataclasses import replace

    from .robot import planar_chain

    r = task.robot
    robot = planar_chain(
        r.lengths,
        r.masses,
        payload=payload,
        tau_min=r.tau_min,
        tau_max=r.tau_max,
        gravity=r.gravity,
        name=r.name,
    )
    return replace(task, robot=robot)


def payload_curriculum(payload: float, step: float = 1.0) -> tuple[float, ...]:
    """Intermediate payloads for :func:`policy_search`: 1, 2, ... kg below ``payload``.

    The unloaded arm can lift itself almost statically, and the starting
    policy does so for payloads up to about 1 kg; each stage makes the swing
    a little harder, and the search starts each from the last stage's best.
    """
    if payload <= step:
        return ()
    return tuple(float(p) for p in np.arange(step, payload - 0.25 * step, step))


def _evaluate_job(job: tuple[LiftTask, NDArray[np.float64]]) -> tuple[float, bool]:
    task, z = job
    return _evaluate(z, task)


def _evaluate(z: NDArray[np.float64], task: LiftTask) -> tuple[float, bool]:
    enc = PolicyEncoding.for_task(task)
    traj = rollout(enc.decode(z), task, kinematics=False)
    return lift_cost(traj, task), lift_success(traj, task).success


def policy_search(
    task: LiftTask,
    *,
    budget: int = 2000,
    seed: int = 0,
    method: str = "cmaes",
    workers: int = 1,
    start: SwitchingPDPolicy | None = None,
    sigma: float = 0.3,
    popsize: int | None = None,
    curriculum: tuple[float, ...] | None = None,
    progress: bool = True,
    patience: int = 25,
    polish: int = 30,
    callback: Callable[[int, float, float, float], None] | None = None,
) -> SearchResult:
    """Search the switching-PD policy space for a low-cost lift.

    The search runs through a payload curriculum: it first learns to lift
    the lightest payload of ``curriculum``, moves on to the next one as soon
    as a rollout meets the success criterion there (or the stage has spent
    its share of the budget), and so on up to the task's own payload, each
    stage starting from the previous stage's best policy.

    Parameters
    ----------
    task : LiftTask
    budget : int, default 2000
        Largest number of rollouts to spend (rounded up to whole generations).
    seed : int, default 0
        Seed of the search's random generator; the result is a function of
        the arguments other than ``workers`` and ``progress``.
    method : {"cmaes", "random"}
        See the module docstring.
    workers : int, default 1
        Processes to run rollouts in; 1 runs them in this process.
    start : SwitchingPDPolicy, optional
        Starting policy; :func:`initial_policy` by default.
    sigma : float, default 0.3
        Initial step size in normalized units (rad for the postures,
        decades for the gains, s for the switch time).
    popsize : int, optional
        Rollouts per generation; ``4 + floor(3 ln d)`` by default (d = 6 n + 1).
    curriculum : tuple of float, optional
        Payloads (kg) of the stages before the task's own; by default
        :func:`payload_curriculum` of the task's payload; ``()`` for none.
    progress : bool, default True
        Show a tqdm progress bar (on stderr).
    patience : int, default 25
        CMA-ES restarts around the stage's best policy after this many
        generations without improving its own best (or when its step has
        shrunk below sigma / 20).
    polish : int, default 30
        Once a policy meets the criterion at the task's payload, stop after
        this many generations without improvement (or at the budget).
    callback : callable, optional
        ``callback(evaluations, best_cost, generation_best, step)`` after each generation.

    Returns
    -------
    SearchResult

    Raises
    ------
    ValueError
        For an unknown method or a non-positive budget, sigma or workers.
    """
    from tqdm.auto import tqdm

    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    budget = int(budget)
    if budget < 1:
        raise ValueError(f"budget must be a positive number of rollouts, got {budget}")
    workers = int(workers)
    if workers < 1:
        raise ValueError(f"workers must be at least 1, got {workers}")
    if not (math.isfinite(sigma) and sigma > 0):
        raise ValueError(f"sigma must be positive, got {sigma!r}")
    target = float(getattr(task.robot, "payload", 0.0))
    stages = payload_curriculum(target) if curriculum is None else tuple(map(float, curriculum))
    if any(not (math.isfinite(p) and 0 <= p) for p in stages):
        raise ValueError(f"curriculum payloads must be non-negative, got {list(stages)}")
    stages = (*stages, target)
    stage_tasks = [with_payload(task, p) for p in stages[:-1]] + [task]
    # Every stage but the last may spend at most this many rollouts.
    stage_budget = max(1, budget // (2 * len(stages))) if len(stages) > 1 else budget

    enc = PolicyEncoding.for_task(task)
    d = enc.size
    lam = int(popsize) if popsize is not None else 4 + int(3 * math.log(d))
    if lam < 2:
        raise ValueError(f"popsize must be at least 2, got {popsize}")
    rng = np.random.default_rng(seed)
    z0 = PolicyEncoding.for_task(stage_tasks[0]).encode(
        start if start is not None else initial_policy(task)
    )
    t_start = time.perf_counter()

    pool = ProcessPoolExecutor(max_workers=workers) if workers > 1 else None

    def evaluate(zs, stage_task) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        jobs = [(stage_task, z) for z in zs]
        if pool is None:
            out = [_evaluate_job(j) for j in jobs]
        else:
            out = list(pool.map(_evaluate_job, jobs))
        return np.array([c for c, _ in out]), np.array([ok for _, ok in out])

    history: list[float] = []
    payloads: list[float] = []
    restarts = 0
    first_success = None
    bar = tqdm(total=budget, desc=f"lift search ({method})", unit="rollout", disable=not progress)
    try:
        k = 0
        cur = stage_tasks[0]
        cur_enc = PolicyEncoding.for_task(cur)
        best_z = z0
        costs0, ok0 = evaluate([z0], cur)
        best_cost, best_ok = float(costs0[0]), bool(ok0[0])
        evals, stage_start = 1, 1
        bar.update(1)
        stepper = _CMAES(z0, sigma, lam, rng) if method == "cmaes" else None
        run_best, stall, since_best = best_cost, 0, 0
        step = sigma
        # Random search: the step decays geometrically to 1/20 of sigma over the budget.
        decay = (0.05) ** (lam / max(budget, 1))
        while evals < budget:
            final = k == len(stages) - 1
            if final and best_ok and since_best >= polish:
                break
            if not final and (best_ok or evals - stage_start >= stage_budget):
                # Next payload: start from this stage's best.
                k += 1
                cur = stage_tasks[k]
                cur_enc = PolicyEncoding.for_task(cur)
                best_z = cur_enc.clip(best_z)
                c, ok = evaluate([best_z], cur)
                best_cost, best_ok = float(c[0]), bool(ok[0])
                evals += 1
                bar.update(1)
                stage_start = evals
                if stepper is not None:
                    stepper = _CMAES(best_z, sigma, lam, rng)
                run_best, stall, since_best = best_cost, 0, 0
                if k == len(stages) - 1 and best_ok and first_success is None:
                    first_success = evals
                continue
            if stepper is not None:
                raw = stepper.ask()
            else:
                raw = [best_z + step * rng.standard_normal(d) for _ in range(lam)]
            zs = [cur_enc.clip(z) for z in raw]
            costs, oks = evaluate(zs, cur)
            evals += len(zs)
            bar.update(len(zs))
            i = int(np.argmin(costs))
            since_best += 1
            if costs[i] < best_cost:
                best_cost, best_z, best_ok = float(costs[i]), zs[i], bool(oks[i])
                since_best = 0
            if not best_ok and oks.any():
                # A successful rollout that is not the cheapest: keep the cheapest success.
                j = int(np.flatnonzero(oks)[np.argmin(costs[oks])])
                best_cost, best_z, best_ok = float(costs[j]), zs[j], True
                since_best = 0
            if final and best_ok and first_success is None:
                first_success = evals
            if stepper is not None:
                # Bounds: the clipped candidate is simulated; CMA-ES is told the raw one with
                # a penalty on its distance outside the box, so that the mean and the step
                # size do not run away along a bound (repair-and-penalize handling).
                outside = np.array([np.sum((r - z) ** 2) for r, z in zip(raw, zs)])
                stepper.tell(raw, costs + BOUND_PENALTY * outside)
                stall = 0 if costs[i] < run_best - 1e-6 else stall + 1
                run_best = min(run_best, float(costs[i]))
                if stall >= patience or stepper.sigma < 0.05 * sigma:
                    restarts += 1
                    stepper = _CMAES(best_z, sigma / 2.0, lam, rng)
                    run_best, stall = math.inf, 0
            else:
                step *= decay
            history.append(best_cost)
            payloads.append(stages[k])
            bar.set_postfix(kg=f"{stages[k]:g}", cost=f"{best_cost:.4f}")
            if callback is not None:
                callback(evals, best_cost, float(costs.min()), stepper.sigma if stepper else step)
    finally:
        bar.close()
        if pool is not None:
            pool.shutdown()
    policy = enc.decode(best_z)
    traj = rollout(policy, task, kinematics=False)
    return SearchResult(
        policy=policy,
        cost=lift_cost(traj, task),
        success=lift_success(traj, task),
        history=np.array(history),
        stage_payloads=np.array(payloads),
        evaluations=evals,
        method=method,
        seed=int(seed),
        wall_time=time.perf_counter() - t_start,
        restarts=restarts,
        curriculum=stages,
        first_success=first_success,
    )


class _CMAES:
    """A compact CMA-ES (Hansen, "The CMA Evolution Strategy: A Tutorial", 2016)."""

    def __init__(
        self,
        mean: NDArray,
        sigma: float,
        lam: int,
        rng: np.random.Generator,
        *,
        elitist: bool = True,
        best: float = math.inf,
    ):
        d = mean.size
        self.elitist, self.best = elitist, best
        self.d, self.lam, self.rng = d, lam, rng
        self.mean = np.array(mean, dtype=float)
        self.sigma = float(sigma)
        mu = lam // 2
        w = math.log(mu + 0.5) - np.log(np.arange(1, mu + 1))
        self.w = w / w.sum()
        self.mu = mu
        self.mueff = 1.0 / np.sum(self.w**2)
        me = self.mueff
        self.cc = (4 + me / d) / (d + 4 + 2 * me / d)
        self.cs = (me + 2) / (d + me + 5)
        self.c1 = 2 / ((d + 1.3) ** 2 + me)
        self.cmu = min(1 - self.c1, 2 * (me - 2 + 1 / me) / ((d + 2) ** 2 + me))
        self.damps = 1 + 2 * max(0.0, math.sqrt((me - 1) / (d + 1)) - 1) + self.cs
        self.chin = math.sqrt(d) * (1 - 1 / (4 * d) + 1 / (21 * d * d))
        self.pc = np.zeros(d)
        self.ps = np.zeros(d)
        self.C = np.eye(d)
        self.B = np.eye(d)
        self.D = np.ones(d)
        self.gen = 0

    def ask(self) -> list[NDArray]:
        self._z = self.rng.standard_normal((self.lam, self.d))
        y = self._z @ (self.B * self.D).T
        return [self.mean + self.sigma * yi for yi in y]

    def tell(self, xs: list[NDArray], costs: NDArray) -> None:
        d = self.d
        order = np.argsort(costs)[: self.mu]
        X = np.array(xs)[order]
        old = self.mean
        self.mean = self.w @ X
        if self.elitist and costs[order[0]] < self.best:
            # Elitist mean: jump to a new best-so-far.  On this rugged, chaotic cost the
            # recombined mean otherwise drifts away from rare good swings.
            self.best = float(costs[order[0]])
            self.mean = X[0].copy()
        y = (self.mean - old) / self.sigma
        invsqrtC = (self.B / self.D) @ self.B.T
        self.ps = (1 - self.cs) * self.ps + math.sqrt(self.cs * (2 - self.cs) * self.mueff) * (
            invsqrtC @ y
        )
        self.gen += 1
        hsig = np.linalg.norm(self.ps) / math.sqrt(
            1 - (1 - self.cs) ** (2 * self.gen)
        ) / self.chin < 1.4 + 2 / (d + 1)
        self.pc = (1 - self.cc) * self.pc + hsig * math.sqrt(
            self.cc * (2 - self.cc) * self.mueff
        ) * y
        Y = (X - old) / self.sigma
        self.C = (
            (1 - self.c1 - self.cmu) * self.C
            + self.c1 * (np.outer(self.pc, self.pc) + (1 - hsig) * self.cc * (2 - self.cc) * self.C)
            + self.cmu * (Y.T * self.w) @ Y
        )
        self.sigma *= math.exp((self.cs / self.damps) * (np.linalg.norm(self.ps) / self.chin - 1))
        self.sigma = min(self.sigma, 2.0)
        self.C = np.triu(self.C) + np.triu(self.C, 1).T
        evals, vecs = np.linalg.eigh(self.C)
        self.D = np.sqrt(np.maximum(evals, 1e-20))
        self.B = vecs
