"""A small CMA-ES, the optimizer of the policy search."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

__all__ = ["CMAES"]


class CMAES:
    """A compact CMA-ES: Hansen's (mu/mu_w, lambda) evolution strategy with covariance adaptation.

    After N. Hansen, "The CMA Evolution Strategy: A Tutorial" (2016), with an
    elitist mean (the mean jumps to a new best-so-far sample, which keeps rare
    good samples of a rugged cost) and the step size capped at 2.

    Parameters
    ----------
    mean : (d,) ndarray
        Initial mean.
    sigma : float
        Initial step size.
    lam : int
        Samples per generation.
    rng : numpy.random.Generator
    elitist : bool, default True
    best : float, default inf
        Best cost seen so far (for the elitist mean).

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> es = CMAES(np.array([3.0, -2.0]), 1.0, 8, rng)
    >>> for _ in range(60):
    ...     xs = es.ask()
    ...     es.tell(xs, np.array([x @ x for x in xs]))
    >>> bool(np.linalg.norm(es.mean) < 1e-3)
    True
    """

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
