"""What a sweep keeps: reduced statistics of r*, merged across blocks, and the result."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ._spec import SweepSpec

__all__ = ["SweepStats", "SweepResult"]


@dataclass
class SweepStats:
    """Reduced statistics of a set of states; merge with :meth:`merge`.

    ``*_moving`` refers to r* at the sweep's joint speed, ``*_static`` to r*
    at rest.  Histograms use the shared ``edges``; values beyond the last
    edge are counted in ``above_*`` (and not in the histogram).

    Attributes
    ----------
    count : int
    edges : (B + 1,) ndarray
    hist_moving, hist_static : (B,) int ndarray
    above_moving, above_static : int
    sum_moving, sum_static : float
        Sums of r* (for the means).
    min_moving, min_static : float
        Smallest r* seen (inf when empty).
    zero_moving, zero_static : int
        States with r* = 0 (zero acceleration on or outside the polytope).
    worst_index : (k,) int ndarray
        State numbers of the k states with the smallest moving r*, ascending
        (ties by state number).
    worst_moving, worst_static : (k,) ndarray
    worst_q, worst_qd : (k, n) ndarray
    """

    count: int
    edges: NDArray[np.float64]
    hist_moving: NDArray[np.int64]
    hist_static: NDArray[np.int64]
    above_moving: int = 0
    above_static: int = 0
    sum_moving: float = 0.0
    sum_static: float = 0.0
    min_moving: float = math.inf
    min_static: float = math.inf
    zero_moving: int = 0
    zero_static: int = 0
    worst_index: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, np.int64))
    worst_moving: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    worst_static: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    worst_q: NDArray[np.float64] | None = None
    worst_qd: NDArray[np.float64] | None = None

    @classmethod
    def empty(cls, edges: NDArray[np.float64], n: int) -> SweepStats:
        B = edges.size - 1
        return cls(
            0,
            edges,
            np.zeros(B, np.int64),
            np.zeros(B, np.int64),
            worst_q=np.zeros((0, n)),
            worst_qd=np.zeros((0, n)),
        )

    @classmethod
    def of_states(cls, ids, Q, QD, moving, static, edges, worst: int) -> SweepStats:
        top = np.lexsort((ids, moving))[:worst]
        return cls(
            count=int(ids.size),
            edges=edges,
            hist_moving=np.histogram(moving, edges)[0],
            hist_static=np.histogram(static, edges)[0],
            above_moving=int(np.sum(moving > edges[-1])),
            above_static=int(np.sum(static > edges[-1])),
            sum_moving=float(np.sum(moving)),
            sum_static=float(np.sum(static)),
            min_moving=float(moving.min(initial=math.inf)),
            min_static=float(static.min(initial=math.inf)),
            zero_moving=int(np.sum(moving <= 0)),
            zero_static=int(np.sum(static <= 0)),
            worst_index=ids[top],
            worst_moving=moving[top],
            worst_static=static[top],
            worst_q=Q[top],
            worst_qd=QD[top],
        )

    def merge(self, other: SweepStats, worst: int) -> SweepStats:
        """The statistics of both sets of states (keeping the ``worst`` smallest)."""
        idx = np.concatenate([self.worst_index, other.worst_index])
        mov = np.concatenate([self.worst_moving, other.worst_moving])
        top = np.lexsort((idx, mov))[:worst]
        return SweepStats(
            count=self.count + other.count,
            edges=self.edges,
            hist_moving=self.hist_moving + other.hist_moving,
            hist_static=self.hist_static + other.hist_static,
            above_moving=self.above_moving + other.above_moving,
            above_static=self.above_static + other.above_static,
            sum_moving=self.sum_moving + other.sum_moving,
            sum_static=self.sum_static + other.sum_static,
            min_moving=min(self.min_moving, other.min_moving),
            min_static=min(self.min_static, other.min_static),
            zero_moving=self.zero_moving + other.zero_moving,
            zero_static=self.zero_static + other.zero_static,
            worst_index=idx[top],
            worst_moving=mov[top],
            worst_static=np.concatenate([self.worst_static, other.worst_static])[top],
            worst_q=np.concatenate([self.worst_q, other.worst_q])[top],
            worst_qd=np.concatenate([self.worst_qd, other.worst_qd])[top],
        )


@dataclass(frozen=True)
class SweepResult:
    """What :func:`sweep` found.

    Attributes
    ----------
    robot : str
    spec : SweepSpec
    stats : SweepStats
    global_radius : float
        Graettinger & Krogh's global acceleration radius over the sampled
        range at the sweep's joint speed: ``min r*`` (m/s^2).
    global_radius_static : float
        The same at rest.
    mean_radius, mean_radius_static : float
    scheduler : str
        ``"in-process"`` or the Dask scheduler address.
    task_axes : tuple of str
        The task components r* was measured in.
    task_scale : tuple of float or None
        Their weights (None: the task's own units).
    """

    robot: str
    spec: SweepSpec
    stats: SweepStats
    global_radius: float
    global_radius_static: float
    mean_radius: float
    mean_radius_static: float
    scheduler: str
    task_axes: tuple[str, ...] = ()
    task_scale: tuple[float, ...] | None = None

    def to_dict(self) -> dict:
        s, st = self.spec, self.stats
        return {
            "robot": self.robot,
            "task_axes": list(self.task_axes),
            "task_scale": None if self.task_scale is None else list(self.task_scale),
            "states": s.count,
            "mode": "grid (cell-centred)" if s.grid is not None else "samples",
            "grid": s.grid,
            "samples": None if s.grid is not None else s.samples,
            "seed": s.seed,
            "speed": s.speed,
            "direction": None if s.direction is None else list(s.direction),
            "direction_mode": "given" if s.direction is not None else "sampled per state",
            "q_low": list(s.q_low),
            "q_high": list(s.q_high),
            "chunk_size": s.chunk_size,
            "scheduler": self.scheduler,
            "global_radius": self.global_radius,
            "global_radius_static": self.global_radius_static,
            "mean_radius": self.mean_radius,
            "mean_radius_static": self.mean_radius_static,
            "states_with_zero_radius": st.zero_moving,
            "states_with_zero_radius_static": st.zero_static,
            "above_histogram": st.above_moving,
            "above_histogram_static": st.above_static,
        }
