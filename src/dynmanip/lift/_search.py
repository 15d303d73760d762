"""Direct policy search for the lift: CMA-ES with IPOP restarts, or random search.

``method="cmaes"`` (default): a compact CMA-ES (:class:`~dynmanip.lift.CMAES`)
over the normalized parameter vector (:class:`~dynmanip.lift.PolicyEncoding`,
the second reference posture fixed at upright), restarted from the start with
twice the population when it stalls (IPOP).  ``method="random"``: the random
search of Rosenstein & Barto (IJCAI 2001), batched as a (1 + lambda) search:
each generation perturbs the best policy so far with isotropic Gaussian noise
whose step decays geometrically, and keeps the best perturbation if it lowers
the cost.  Both are seeded; each generation's rollouts are simulated at once
(:mod:`._batch`), split over ``workers`` processes.

By default the task's payload is searched directly: the cost
(:func:`~dynmanip.lift.lift_cost`) measures how close to holding upright the
swing ever comes, which is smooth enough in the parameters for that.  A
payload continuation is still available (``curriculum``): it lifts the
lightest payload first, then the next, ... up to the task's payload, each
stage starting from the last stage's *successful* policy; a stage that finds
no success within its share of the budget is split in two (halfway from the
last payload lifted).
"""

from __future__ import annotations

import math
import signal
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .._validation import MAX_BUDGET, MAX_WORKERS, check_count
from ._batch import batch_rollout
from ._control import SwitchingPDPolicy
from ._encoding import PolicyEncoding
from ._steppers import BOUND_PENALTY, _RandomSteps, _RestartingCMAES
from ._task import (
    LiftTask,
    SuccessReport,
    cost_batch,
    hold_decay_rate,
    initial_policy,
    lift_cost,
    lift_success,
    rollout,
    success_batch,
    with_payload,
)

__all__ = [
    "BOUND_PENALTY",
    "HOLD_PENALTY",
    "METHODS",
    "SearchResult",
    "hold_penalty",
    "policy_search",
]

METHODS = ("cmaes", "random")
"""Search methods accepted by :func:`policy_search`."""

MIN_STEP = 0.2
"""Smallest payload step (kg) the continuation splits a failed stage into."""


HOLD_PENALTY = 10.0
"""Search cost added for second-phase gains whose hold decays at no rate (see ``hold_penalty``)."""

DEFAULT_POPSIZE = 24
"""Rollouts per generation of the first CMA-ES run (doubled at each restart)."""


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
        The payloads of the stages tried, in order, ending with the task's if reached
        (halfway stages inserted where a heavier one found no success are included).
    first_success : int or None
        Rollouts spent when a policy first met the criterion at the task's payload.
    interrupted : bool
        The search was stopped by Ctrl-C (KeyboardInterrupt); the result is the best so far.
    history_rollouts : (g,) ndarray
        Rollouts spent at the end of each generation of ``history``.
    lifted : tuple of float
        The payloads (kg) at which a policy met the success criterion, in order.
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
    interrupted: bool = False
    history_rollouts: NDArray[np.float64] | None = None
    lifted: tuple = ()


def _evaluate_job(job: tuple[LiftTask, PolicyEncoding, NDArray]) -> tuple[NDArray, NDArray]:
    """Cost and success of the rows of ``Z`` on ``task``: one batched simulation."""
    task, enc, Z = job
    theta = enc.theta(Z)
    run = batch_rollout(task.robot, theta, task.q_start, duration=task.duration, dt=task.dt)
    costs = cost_batch(run.t, run.q, run.qd, run.potential, task) + hold_penalty(task, theta)
    ok = success_batch(run.t, run.q, run.qd, task)[0] & run.finite
    return costs, ok


def hold_penalty(task: LiftTask, theta: NDArray[np.float64]) -> NDArray[np.float64]:
    """The search's penalty on second-phase gains whose hold settles too slowly, shape (p,).

    ``HOLD_PENALTY * max(0, 1 - rate / task.hold_rate)^2`` with ``rate`` the
    :func:`~dynmanip.lift.hold_decay_rate` of ``kp2``, ``kd2`` (rows of ``theta``, the
    :meth:`~dynmanip.lift.SwitchingPDPolicy.to_vector` layout); 0 when ``hold_rate`` is 0.
    """
    theta = np.atleast_2d(theta)
    if not task.hold_rate:
        return np.zeros(len(theta))
    n = task.robot.n
    rate = hold_decay_rate(task, theta[:, 4 * n : 5 * n], theta[:, 5 * n : 6 * n])
    return HOLD_PENALTY * np.maximum(0.0, 1.0 - rate / task.hold_rate) ** 2


def _ignore_sigint() -> None:
    """Worker processes leave Ctrl-C to the search, which keeps its best policy and stops."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class _Rollouts:
    """Cost and success of candidate vectors on a task: the population simulated at once,
    split into one batch per worker process."""

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self.pool = (
            ProcessPoolExecutor(max_workers=workers, initializer=_ignore_sigint)
            if workers > 1
            else None
        )

    def __call__(self, zs, task: LiftTask, enc: PolicyEncoding) -> tuple[NDArray, NDArray]:
        Z = np.array(zs, dtype=float, ndmin=2)
        if self.pool is None or len(Z) < 2:
            return _evaluate_job((task, enc, Z))
        chunks = np.array_split(Z, min(self.workers, len(Z)))
        out = list(self.pool.map(_evaluate_job, [(task, enc, c) for c in chunks]))
        return np.concatenate([c for c, _ in out]), np.concatenate([ok for _, ok in out])

    def close(self) -> None:
        if self.pool is not None:
            self.pool.shutdown(cancel_futures=True)


def check_search_size(budget: int, workers: int) -> tuple[int, int]:
    """Refuse a budget above :data:`~dynmanip._validation.MAX_BUDGET` rollouts or more than
    :data:`~dynmanip._validation.MAX_WORKERS` processes, saying the limit and why; returns
    both as ints (2.7, "5" and inf are refused, not truncated)."""
    return (
        check_count(
            "budget", budget, maximum=MAX_BUDGET, why="about 36 hours of rollouts on one core"
        ),
        check_count("workers", workers, maximum=MAX_WORKERS, why="processes on this machine"),
    )


def _checked(method, budget, workers, sigma, popsize, d: int) -> tuple[int, int, int]:
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    budget, workers = check_search_size(budget, workers)
    if not (math.isfinite(sigma) and sigma > 0):
        raise ValueError(f"sigma must be positive, got {sigma!r}")
    lam = popsize if popsize is not None else DEFAULT_POPSIZE
    lam = check_count("popsize", lam, minimum=2, maximum=MAX_BUDGET, why="rollouts per generation")
    return budget, workers, lam


def policy_search(
    task: LiftTask,
    *,
    budget: int = 2000,
    seed: int = 0,
    method: str = "cmaes",
    workers: int = 1,
    start: SwitchingPDPolicy | None = None,
    sigma: float = 0.1,
    popsize: int | None = None,
    curriculum: tuple[float, ...] | None = None,
    progress: bool = True,
    patience: int = 30,
    polish: int = 15,
    callback: Callable[[int, float, float, float], None] | None = None,
    search_ref2: bool = False,
    search_gains2: bool = False,
) -> SearchResult:
    """Search the switching-PD policy space for a low-cost lift.

    With a ``curriculum`` the search runs through a payload continuation: it first learns
    to lift the lightest payload of ``curriculum``, moves on to the next one only once
    a rollout meets the success criterion there, and so on up to the task's
    own payload, each stage starting from the previous stage's successful
    policy.  A stage that spends an eighth of the budget without a success is
    replaced by one halfway between the last payload lifted and it (down to
    steps of ``MIN_STEP`` kg).  Ctrl-C (KeyboardInterrupt) stops the search and
    returns the best policy so far, with ``interrupted=True``.

    Parameters
    ----------
    task : LiftTask
    budget : int, default 2000
        Largest number of rollouts to spend (rounded up to whole generations), at
        most ``MAX_BUDGET`` (10^6).
    seed : int, default 0
        Seed of the search's random generator; the result is a function of
        the arguments other than ``workers`` and ``progress``.
    method : {"cmaes", "random"}
        See the module docstring.
    workers : int, default 1
        Processes to run rollouts in (at most ``MAX_WORKERS``, 256); 1 runs them in
        this process.
    start : SwitchingPDPolicy, optional
        Starting policy; :func:`initial_policy` by default.
    sigma : float, default 0.1
        Initial step size in normalized units (rad for the postures,
        decades for the gains, s for the switch time).  With the approach
        cost (:class:`LiftTask`) 0.1 reaches 6.5 kg directly; under the old
        end-of-episode cost, which is chaotic in the parameters, only much
        smaller steps (0.03-0.05) made progress.
    popsize : int, optional
        Rollouts per generation of the first CMA-ES run, ``DEFAULT_POPSIZE``
        (24) by default; each IPOP restart doubles it.
    curriculum : tuple of float, optional
        Payloads (kg) of the stages before the task's own; by default none
        (the task's payload is searched directly);
        :func:`payload_curriculum` gives the 0.5 kg steps used before.
    progress : bool, default True
        Show a tqdm progress bar (on stderr).
    patience : int, default 30
        CMA-ES restarts (IPOP: from the stage's start, twice the population)
        after this many generations without lowering its own best by 1% (or
        when its step has shrunk below sigma / 20).
    polish : int, default 15
        Once a policy meets the criterion at the task's payload, stop after
        this many generations without lowering its cost by 1% (or at the budget).
    callback : callable, optional
        ``callback(evaluations, best_cost, generation_best, step)`` after each generation.
    search_ref2 : bool, default False
        Search the second phase's reference posture too; by default it is
        upright (see :class:`PolicyEncoding`).
    search_gains2 : bool, default False
        Search the second phase's gains too; by default they are
        :data:`~dynmanip.lift.PHASE2_LOG_GAINS` (for three joints).

    Returns
    -------
    SearchResult

    Raises
    ------
    ValueError
        For an unknown method or a non-positive budget, sigma or workers.
    """
    from tqdm.auto import tqdm

    fixed = {"search_ref2": search_ref2, "search_gains2": search_gains2}
    enc = PolicyEncoding.for_task(task, **fixed)
    budget, workers, lam = _checked(method, budget, workers, sigma, popsize, enc.size)
    target = task.robot.payload
    stages = () if curriculum is None else tuple(map(float, curriculum))
    if any(not (math.isfinite(p) and 0 <= p) for p in stages):
        raise ValueError(f"curriculum payloads must be non-negative, got {list(stages)}")
    rng = np.random.default_rng(seed)
    z0 = enc.clip(
        PolicyEncoding.for_task(
            with_payload(task, stages[0] if stages else target), **fixed
        ).encode(start if start is not None else initial_policy(task))
    )
    t_start = time.perf_counter()
    bar = tqdm(total=budget, desc=f"lift search ({method})", unit="rollout", disable=not progress)
    run = _Continuation(
        task, stages, budget, lam, sigma, patience, polish, method, rng, workers, fixed
    )
    try:
        run.search(z0, bar, callback)
    except KeyboardInterrupt:
        run.interrupted = True
    finally:
        bar.close()
        run.evaluate.close()
    policy = enc.decode(run.final_z)
    traj = rollout(policy, task, kinematics=False)
    return SearchResult(
        policy=policy,
        cost=lift_cost(traj, task),
        success=lift_success(traj, task),
        history=np.array(run.history),
        stage_payloads=np.array(run.payloads),
        evaluations=run.evals,
        method=method,
        seed=int(seed),
        wall_time=time.perf_counter() - t_start,
        restarts=run.restarts,
        curriculum=tuple(run.tried),
        first_success=run.first_success,
        interrupted=run.interrupted,
        history_rollouts=np.array(run.at_evals, dtype=float),
        lifted=tuple(run.solved),
    )


class _Continuation:
    """The payload continuation of :func:`policy_search`.

    A stage is a payload.  The search moves on to a heavier payload only once
    a policy meets the success criterion at the current one (the planned
    stages, then the task's payload); a stage that spends its share of the
    budget without a success is replaced by one halfway between the last
    solved payload and it, started again from the last solved policy.  So
    every stage starts from a policy that lifts a payload close to its own.
    """

    def __init__(
        self, task, stages, budget, lam, sigma, patience, polish, method, rng, workers, fixed
    ):
        self.task, self.target = task, task.robot.payload
        self.planned = [p for p in stages if p < self.target] + [self.target]
        self.budget, self.lam, self.sigma0 = budget, lam, sigma
        self.patience, self.polish, self.method, self.rng = patience, polish, method, rng
        # A stage that finds no success within an eighth of the budget is split in two.
        self.stage_budget = max(4 * lam, budget // 8)
        self.evaluate = _Rollouts(workers)
        self.evals = 0
        self.history: list[float] = []
        self.payloads: list[float] = []
        self.at_evals: list[int] = []
        self.solved: list[float] = []
        self.tried: list[float] = []
        self.first_success: int | None = None
        self.interrupted = False
        self.restarts = 0
        self.final_z = None
        self.final_cost, self.final_ok = math.inf, False
        self.fixed = fixed  # which parts of the policy the encoding fixes

    def _eval(self, zs, task, enc, bar):
        costs, oks = self.evaluate(zs, task, enc)
        self.evals += len(zs)
        bar.update(len(zs))
        return costs, oks

    def search(self, z0, bar, callback) -> None:
        solved_z, solved_p = z0, None
        self.final_z = z0
        queue = list(self.planned)
        while queue and self.evals < self.budget:
            payload = queue[0]
            final = payload == self.target
            task = self.task if final else with_payload(self.task, payload)
            if not self.tried or self.tried[-1] != payload:
                self.tried.append(payload)
            z, cost, ok = self._stage(task, solved_z, final, bar, callback)
            if final:
                self._offer(z, cost, ok)
            if ok:
                queue.pop(0)
                solved_z, solved_p = z, payload
                if not final and self.final_cost == math.inf:
                    self.final_z = z  # until the task's payload is tried: the heaviest lift
                self.solved.append(payload)
                if not bar.disable:
                    bar.write(f"lifted {payload:g} kg after {self.evals} rollouts")
                if final:
                    return
            elif self.evals < self.budget:
                lighter = 0.0 if solved_p is None else solved_p
                if payload - lighter >= MIN_STEP:
                    # No success: try a payload halfway from the last one solved.
                    queue.insert(0, 0.5 * (lighter + payload))
                else:  # no finer step: go on from the best attempt at this payload
                    solved_z = z

    def _offer(self, z, cost: float, ok: bool) -> None:
        """Keep ``z`` as the result if it beats the best at the task's payload so far (a
        success beats a failure; then the lower cost wins), and count the first success."""
        if (ok and not self.final_ok) or (ok == self.final_ok and cost <= self.final_cost):
            self.final_z, self.final_cost, self.final_ok = z, cost, ok
        if ok and self.first_success is None:
            self.first_success = self.evals

    def _stage(self, task, z_start, final, bar, callback):
        """Search one payload from ``z_start``; returns the best (z, cost, success)."""
        enc = PolicyEncoding.for_task(task, **self.fixed)
        best_z = enc.clip(z_start)
        c, ok = self._eval([best_z], task, enc, bar)
        best_cost, best_ok = float(c[0]), bool(ok[0])
        if final:
            self._offer(best_z, best_cost, best_ok)
        if best_ok and not final:
            return best_z, best_cost, best_ok
        spent = 0
        if self.method == "cmaes":
            stepper = _RestartingCMAES(
                best_z, self.sigma0, self.lam, self.rng, self.patience, enc.free, best_cost
            )
        else:
            stepper = _RandomSteps(
                best_z, self.sigma0, self.lam, self.budget, self.rng, self.patience
            )
        since_best = 0
        # The task's own payload is split too when it follows other stages; once it is
        # lifted, the rest of the budget polishes the lift.
        split = not final or len(self.planned) > 1
        while self.evals < self.budget:
            if best_ok and (not final or since_best >= self.polish):
                break
            if split and not best_ok and spent >= self.stage_budget:
                break
            raw = stepper.ask(best_z)
            zs = [enc.clip(z) for z in raw]
            costs, oks = self._eval(zs, task, enc, bar)
            spent += len(zs)
            since_best += 1
            # A success replaces a failure; among the same kind, the cheaper one wins.
            key = np.where(oks, costs, costs + 1e6)
            i = int(np.argmin(key))
            if (oks[i] and not best_ok) or (oks[i] == best_ok and costs[i] < best_cost):
                # Polishing a success goes on while it gains more than 1% per generation.
                if not (best_ok and costs[i] > 0.99 * best_cost):
                    since_best = 0
                best_cost, best_z, best_ok = float(costs[i]), zs[i], bool(oks[i])
                if final:
                    self._offer(best_z, best_cost, best_ok)
            stepper.tell(raw, zs, costs, best_z)
            self.history.append(best_cost)
            self.payloads.append(task.robot.payload)
            self.at_evals.append(self.evals)
            bar.set_postfix(kg=f"{task.robot.payload:g}", cost=f"{best_cost:.4f}", ok=best_ok)
            if callback is not None:
                callback(self.evals, best_cost, float(costs.min()), stepper.sigma)
        self.restarts += stepper.restarts
        return best_z, best_cost, best_ok
