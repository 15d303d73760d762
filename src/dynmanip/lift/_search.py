"""Direct policy search for the lift: CMA-ES or random search through a payload curriculum.

``method="cmaes"`` (default): a compact CMA-ES (:class:`~dynmanip.lift.CMAES`)
over the normalized parameter vector (:class:`~dynmanip.lift.PolicyEncoding`),
restarted around the best policy so far with half the initial step when it
stalls.  ``method="random"``: the random search of Rosenstein & Barto (IJCAI
2001), batched as a (1 + lambda) search: each generation perturbs the best
policy so far with isotropic Gaussian noise whose step decays geometrically,
and keeps the best perturbation if it lowers the cost.  Both are seeded and
evaluate each generation's rollouts in parallel when ``workers > 1`` (a
:class:`concurrent.futures.ProcessPoolExecutor`; robots pickle).  The search
runs through a payload curriculum (:func:`~dynmanip.lift.payload_curriculum`),
moving to a heavier payload whenever a policy lifts the current one.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .._validation import MAX_BUDGET, MAX_WORKERS, check_count
from ._cmaes import CMAES
from ._control import SwitchingPDPolicy
from ._encoding import PolicyEncoding
from ._task import (
    LiftTask,
    SuccessReport,
    initial_policy,
    lift_cost,
    lift_success,
    payload_curriculum,
    rollout,
    with_payload,
)

__all__ = ["BOUND_PENALTY", "METHODS", "SearchResult", "policy_search"]

METHODS = ("cmaes", "random")
"""Search methods accepted by :func:`policy_search`."""

BOUND_PENALTY = 1.0
"""Cost added per squared normalized unit a CMA-ES sample lies outside the parameter box."""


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


def _evaluate_job(job: tuple[LiftTask, NDArray[np.float64]]) -> tuple[float, bool]:
    task, z = job
    traj = rollout(PolicyEncoding.for_task(task).decode(z), task, kinematics=False)
    return lift_cost(traj, task), lift_success(traj, task).success


class _Rollouts:
    """Cost and success of candidate vectors on a task, in this process or a process pool."""

    def __init__(self, workers: int) -> None:
        self.pool = ProcessPoolExecutor(max_workers=workers) if workers > 1 else None

    def __call__(self, zs, task: LiftTask) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        jobs = [(task, z) for z in zs]
        out = (
            [_evaluate_job(j) for j in jobs]
            if self.pool is None
            else self.pool.map(_evaluate_job, jobs)
        )
        out = list(out)
        return np.array([c for c, _ in out]), np.array([ok for _, ok in out])

    def close(self) -> None:
        if self.pool is not None:
            self.pool.shutdown()


class _RandomSteps:
    """The (1 + lambda) random search: Gaussian steps around the best, decaying geometrically
    to 1/20 of sigma over the budget."""

    def __init__(self, sigma: float, lam: int, budget: int, rng) -> None:
        self.step, self.lam, self.rng = sigma, lam, rng
        self.decay = 0.05 ** (lam / max(budget, 1))
        self.restarts = 0

    def restart(self, z) -> None:
        """A new curriculum stage starts from ``z`` (the step keeps decaying)."""

    def ask(self, best_z) -> list[NDArray[np.float64]]:
        return [best_z + self.step * self.rng.standard_normal(best_z.size) for _ in range(self.lam)]

    def tell(self, raw, zs, costs, best_z) -> None:
        self.step *= self.decay

    @property
    def sigma(self) -> float:
        return self.step


class _RestartingCMAES:
    """CMA-ES restarted around the best point with half the initial step when it stalls
    (``patience`` generations without improving its own best, or its step below sigma / 20)."""

    def __init__(self, z0, sigma: float, lam: int, rng, patience: int) -> None:
        self.sigma0, self.lam, self.rng, self.patience = sigma, lam, rng, patience
        self.restarts = 0
        self.restart(z0)

    def restart(self, z, sigma: float | None = None, run_best: float = math.inf) -> None:
        self.es = CMAES(z, self.sigma0 if sigma is None else sigma, self.lam, self.rng)
        self.run_best, self.stall = run_best, 0

    def ask(self, best_z) -> list[NDArray[np.float64]]:
        return self.es.ask()

    def tell(self, raw, zs, costs, best_z) -> None:
        # The clipped candidate is simulated; CMA-ES is told the raw one with a penalty on
        # its distance outside the box, so that the mean and the step size do not run away
        # along a bound (repair-and-penalize handling).
        outside = np.array([np.sum((r - z) ** 2) for r, z in zip(raw, zs)])
        self.es.tell(raw, costs + BOUND_PENALTY * outside)
        generation_best = float(costs.min())
        self.stall = 0 if generation_best < self.run_best - 1e-6 else self.stall + 1
        self.run_best = min(self.run_best, generation_best)
        if self.stall >= self.patience or self.es.sigma < 0.05 * self.sigma0:
            self.restarts += 1
            self.restart(best_z, self.sigma0 / 2.0)

    @property
    def sigma(self) -> float:
        return self.es.sigma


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
    lam = popsize if popsize is not None else 4 + int(3 * math.log(d))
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

    enc = PolicyEncoding.for_task(task)
    budget, workers, lam = _checked(method, budget, workers, sigma, popsize, enc.size)
    target = task.robot.payload
    stages = payload_curriculum(target) if curriculum is None else tuple(map(float, curriculum))
    if any(not (math.isfinite(p) and 0 <= p) for p in stages):
        raise ValueError(f"curriculum payloads must be non-negative, got {list(stages)}")
    stages = (*stages, target)
    stage_tasks = [with_payload(task, p) for p in stages[:-1]] + [task]
    # Every stage but the last may spend at most this many rollouts.
    stage_budget = max(1, budget // (2 * len(stages))) if len(stages) > 1 else budget
    rng = np.random.default_rng(seed)
    z0 = PolicyEncoding.for_task(stage_tasks[0]).encode(
        start if start is not None else initial_policy(task)
    )
    t_start = time.perf_counter()
    evaluate = _Rollouts(workers)
    history: list[float] = []
    payloads: list[float] = []
    first_success = None
    bar = tqdm(total=budget, desc=f"lift search ({method})", unit="rollout", disable=not progress)
    try:
        k, cur = 0, stage_tasks[0]
        cur_enc = PolicyEncoding.for_task(cur)
        best_z = z0
        costs0, ok0 = evaluate([z0], cur)
        best_cost, best_ok = float(costs0[0]), bool(ok0[0])
        evals = stage_start = 1
        bar.update(1)
        if method == "cmaes":
            stepper = _RestartingCMAES(z0, sigma, lam, rng, patience)
            stepper.run_best = best_cost
        else:
            stepper = _RandomSteps(sigma, lam, budget, rng)
        since_best = 0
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
                if method == "cmaes":
                    stepper.restart(best_z, run_best=best_cost)
                since_best = 0
                if k == len(stages) - 1 and best_ok and first_success is None:
                    first_success = evals
                continue
            raw = stepper.ask(best_z)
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
            stepper.tell(raw, zs, costs, best_z)
            history.append(best_cost)
            payloads.append(stages[k])
            bar.set_postfix(kg=f"{stages[k]:g}", cost=f"{best_cost:.4f}")
            if callback is not None:
                callback(evals, best_cost, float(costs.min()), stepper.sigma)
    finally:
        bar.close()
        evaluate.close()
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
        restarts=stepper.restarts,
        curriculum=stages,
        first_success=first_success,
    )
