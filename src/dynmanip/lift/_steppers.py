"""The steppers of :func:`~dynmanip.lift.policy_search`: CMA-ES with IPOP restarts and the
(1 + lambda) random search with restarts.  Each proposes a generation of normalized
policy vectors (``ask``) and learns from their costs (``tell``)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ._cmaes import CMAES

__all__ = ["BOUND_PENALTY", "MAX_POPSIZE"]

BOUND_PENALTY = 1.0
"""Cost added per squared normalized unit a CMA-ES sample lies outside the parameter box."""

MAX_POPSIZE = 192
"""Largest population an IPOP restart grows to."""


class _RandomSteps:
    """The (1 + lambda) random search: Gaussian steps around its run's best, decaying
    geometrically to 1/20 of sigma over the budget; a run that lowers its best by less than
    1% in ``patience`` generations starts again from the stage's start with the initial step
    (without the restart one seed in ten of the 6.5 kg lift spent its whole budget in the
    basin it first found)."""

    def __init__(self, z0, sigma: float, lam: int, budget: int, rng, patience: int) -> None:
        self.sigma0, self.lam, self.rng, self.patience = sigma, lam, rng, patience
        self.z0 = np.array(z0, dtype=float)
        self.decay = 0.05 ** (lam / max(budget, 1))
        self.restarts = 0
        self.step = sigma
        self._restart()

    def _restart(self) -> None:
        self.center, self.run_best, self.stall = self.z0.copy(), math.inf, 0
        self.step = self.sigma0

    def ask(self, best_z) -> list[NDArray[np.float64]]:
        z = self.center
        return [z + self.step * self.rng.standard_normal(z.size) for _ in range(self.lam)]

    def tell(self, raw, zs, costs, best_z) -> None:
        i = int(np.argmin(costs))
        if costs[i] < self.run_best:
            improved = costs[i] < self.run_best - 0.01 * abs(self.run_best) - 1e-9
            self.center, self.run_best = zs[i], float(costs[i])
            self.stall = 0 if improved else self.stall + 1
        else:
            self.stall += 1
        self.step *= self.decay
        if self.stall >= self.patience:
            self.restarts += 1
            self._restart()

    @property
    def sigma(self) -> float:
        return self.step


class _RestartingCMAES:
    """CMA-ES with IPOP restarts (Auger & Hansen 2005): when a run stalls (``patience``
    generations without lowering its own best by 1%, or its step below sigma / 20) a new
    run starts from the stage's starting point with the initial step and twice the
    population (at most ``MAX_POPSIZE``).  It searches only the ``free`` entries of ``z``.

    A stalled run has settled on a swing that comes close to upright but not close enough
    (a local minimum of the approach cost); restarting near it with a smaller step, as this
    search did before, stays in that basin, where a fresh, larger population does not.
    """

    def __init__(
        self, z0, sigma: float, lam: int, rng, patience: int, free, run_best: float = math.inf
    ) -> None:
        self.sigma0, self.lam, self.rng, self.patience = sigma, lam, rng, patience
        self.z0, self.free = np.array(z0, dtype=float), np.asarray(free, dtype=bool)
        self.restarts = 0
        self.restart(lam)
        self.run_best = run_best  # the cost to beat: the stage's starting point's

    def restart(self, lam: int) -> None:
        self.lam = lam
        self.es = CMAES(self.z0[self.free], self.sigma0, lam, self.rng)
        self.run_best, self.stall = math.inf, 0

    def ask(self, best_z) -> list[NDArray[np.float64]]:
        out = []
        for x in self.es.ask():
            z = self.z0.copy()
            z[self.free] = x
            out.append(z)
        return out

    def tell(self, raw, zs, costs, best_z) -> None:
        # The clipped candidate is simulated; CMA-ES is told the raw one with a penalty on
        # its distance outside the box, so that the mean and the step size do not run away
        # along a bound (repair-and-penalize handling).
        outside = np.array([np.sum((r - z) ** 2) for r, z in zip(raw, zs)])
        self.es.tell([r[self.free] for r in raw], costs + BOUND_PENALTY * outside)
        generation_best = float(costs.min())
        improved = generation_best < self.run_best - 0.01 * abs(self.run_best) - 1e-9
        self.stall = 0 if improved else self.stall + 1
        self.run_best = min(self.run_best, generation_best)
        if self.stall >= self.patience or self.es.sigma < 0.05 * self.sigma0:
            self.restarts += 1
            self.restart(min(2 * self.lam, MAX_POPSIZE))

    @property
    def sigma(self) -> float:
        return self.es.sigma
