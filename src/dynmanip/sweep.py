"""Workspace sweeps: how velocity eats into r* over a grid or a sample of joint positions.

A sweep evaluates the acceleration radius r* at many joint positions ``q``
(a grid over the joint limits, or a seeded uniform sample within them), each
twice: at rest (``qd = 0``) and moving at the joint speed ``|qd| = speed``
along a given joint-space direction (or one sampled per state).  It returns
reduced statistics only -- histograms of r* with and without velocity, their
minima, means, the number of states where zero acceleration lies outside the
polytope and the ``worst`` states -- never the raw per-state arrays, so that
it scales to any number of states.

The minimum of r* over the sampled range is the *global acceleration
radius* of Graettinger & Krogh (1988, the paper's reference [6]): the
largest acceleration the end-effector can reach in every direction from
every state of the operating range.  (The paper plots r* per state instead,
its footnote 1.)  A grid or a sample only bounds it from above.

Work is split into chunks of ``chunk_size`` states and chunks into blocks;
chunk ``c`` is generated from ``(seed, c)`` alone, so a block can be computed
anywhere.  :func:`sweep` runs the blocks in this process, or on a Dask
``distributed.Client`` (``client=``): the robot is scattered once to every
worker, each task gets a block number and returns one :class:`SweepStats`,
and the client merges them in block order -- the same merges in the same
order as in-process, hence the same numbers.  At most :data:`IN_FLIGHT`
blocks are submitted ahead of the one being merged, and with ``timeout=``
no wait for the cluster lasts longer than that without an answer
(:class:`ClusterError`).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import (
    MAX_BINS,
    MAX_CHUNK_SIZE,
    MAX_SWEEP_STATES,
    MAX_WORST,
    check_count,
    check_direction,
    check_number,
    check_timeout,
)
from .analysis import DEFAULT_CHUNK_SIZE, analyze_terms_batch

__all__ = [
    "ClusterError",
    "SweepSpec",
    "SweepStats",
    "SweepResult",
    "check_reductions",
    "run_block",
    "sweep",
    "sweep_spec",
]

DEFAULT_BINS = 40

IN_FLIGHT = 64
"""Blocks submitted to a Dask cluster ahead of the one being merged: enough to keep a
large cluster busy, few enough that 10^10 states do not mean 300 000 futures at once."""

_STATES_WHY = "about a week of computing on one core"


@dataclass(frozen=True)
class SweepSpec:
    """Which states a sweep visits; small and picklable, sent to every task.

    Attributes
    ----------
    n : int
        Number of joints.
    q_low, q_high : tuple of float
        Range of each joint (the joint limits, or +-pi where there are none).
    grid : int or None
        Points per joint of a cell-centred grid (``grid ** n`` states: the centres
        of ``grid`` equal cells of each range, so the limits themselves are not
        sampled), or None to sample.
    samples : int
        Number of uniform samples (when ``grid`` is None).
    seed : int
        Seed of the samples and of the sampled directions.
    speed : float
        Joint-speed magnitude ``|qd|`` in rad/s.
    direction : tuple of float or None
        Unit joint-space direction of ``qd``; None samples one per state.
    chunk_size : int
        States per chunk.
    chunks_per_block : int
        Chunks per block (the unit of work of one task).
    """

    n: int
    q_low: tuple[float, ...]
    q_high: tuple[float, ...]
    grid: int | None
    samples: int
    seed: int
    speed: float
    direction: tuple[float, ...] | None
    chunk_size: int = DEFAULT_CHUNK_SIZE
    chunks_per_block: int = 8

    @property
    def count(self) -> int:
        """Number of states."""
        return self.grid**self.n if self.grid is not None else self.samples

    @property
    def n_chunks(self) -> int:
        return math.ceil(self.count / self.chunk_size)

    @property
    def n_blocks(self) -> int:
        return math.ceil(self.n_chunks / self.chunks_per_block)

    def chunk(self, index: int) -> tuple[NDArray[np.int64], NDArray, NDArray]:
        """State indices, ``Q`` and ``QD`` of chunk ``index``, generated from (seed, index)."""
        start = index * self.chunk_size
        stop = min(start + self.chunk_size, self.count)
        ids = np.arange(start, stop, dtype=np.int64)
        lo, hi = np.array(self.q_low), np.array(self.q_high)
        rng = np.random.default_rng([self.seed, index])
        if self.grid is not None:
            # Cell-centred points: K points split each range into K equal cells and sit at
            # their centres.  Including both ends would put the UR arms' +-2 pi limits on the
            # same pose and every point on a multiple of pi (an exact singularity).
            digits = np.array(np.unravel_index(ids, (self.grid,) * self.n)).T
            Q = lo + (digits + 0.5) / self.grid * (hi - lo)
        else:
            Q = rng.uniform(lo, hi, (ids.size, self.n))
        if self.direction is not None:
            D = np.broadcast_to(np.array(self.direction), Q.shape)
        else:
            D = rng.normal(size=Q.shape)
            D /= np.linalg.norm(D, axis=1)[:, None]
        return ids, Q, self.speed * D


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
    """

    robot: str
    spec: SweepSpec
    stats: SweepStats
    global_radius: float
    global_radius_static: float
    mean_radius: float
    mean_radius_static: float
    scheduler: str

    def to_dict(self) -> dict:
        s, st = self.spec, self.stats
        return {
            "robot": self.robot,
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


def sweep_spec(
    robot,
    *,
    grid: int | None = None,
    samples: int | None = None,
    seed: int = 0,
    speed: float = 1.0,
    direction: ArrayLike | None = None,
    chunk_size: int = DEFAULT_CHUNK_SIZE,
    chunks_per_block: int = 8,
) -> SweepSpec:
    """Validate the sweep options and describe the states (see :func:`sweep`)."""
    if (grid is None) == (samples is None):
        raise ValueError("give exactly one of grid= (points per joint) or samples=")
    if grid is not None:
        grid = check_count("grid", grid, maximum=MAX_SWEEP_STATES)
        if grid**robot.n > MAX_SWEEP_STATES:
            states = grid**robot.n  # an int: may be far beyond a float
            shown = f"{states:.3g}" if states < 1e300 else f"about 1e{len(str(states)) - 1}"
            raise ValueError(
                f"grid must give at most {MAX_SWEEP_STATES:.0e} states ({_STATES_WHY}), got "
                f"{grid}^{robot.n} = {shown}; use samples="
            )
    if samples is not None:
        samples = check_count("samples", samples, maximum=MAX_SWEEP_STATES, why=_STATES_WHY)
    speed = check_number("speed", speed, minimum=0, unit="rad/s")
    if isinstance(seed, bool) or int(seed) != seed or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    chunk_size = check_count(
        "chunk_size", chunk_size, maximum=MAX_CHUNK_SIZE, why="about 10 kB of memory per state"
    )
    if isinstance(chunks_per_block, bool) or int(chunks_per_block) != chunks_per_block:
        raise ValueError(f"chunks_per_block must be a positive integer, got {chunks_per_block!r}")
    if chunks_per_block < 1:
        raise ValueError(f"chunks_per_block must be a positive integer, got {chunks_per_block!r}")
    d = None if direction is None else tuple(check_direction("direction", direction, robot.n))
    lo = np.where(np.isfinite(robot.q_min), robot.q_min, -np.pi)
    hi = np.where(np.isfinite(robot.q_max), robot.q_max, np.pi)
    return SweepSpec(
        n=robot.n,
        q_low=tuple(float(v) for v in lo),
        q_high=tuple(float(v) for v in hi),
        grid=None if grid is None else int(grid),
        samples=0 if samples is None else int(samples),
        seed=int(seed),
        speed=speed,
        direction=d,
        chunk_size=int(chunk_size),
        chunks_per_block=int(chunks_per_block),
    )


class ClusterError(RuntimeError):
    """The Dask cluster did not answer in time, has or kept no workers, or lost the work."""


def _on_cluster(client, robot, spec, edges, worst, total, progress, timeout):
    """Run the blocks on ``client``, at most IN_FLIGHT ahead, merging them in block order."""
    from concurrent.futures import CancelledError

    from distributed import KilledWorker

    address = str(client.scheduler.address)
    waits = {} if timeout is None else {"timeout": timeout}
    block_states = spec.chunk_size * spec.chunks_per_block
    try:
        if timeout is not None:
            client.wait_for_workers(1, timeout=timeout)
        remote_robot = client.scatter(robot, broadcast=True, hash=False, **waits)
    except (TimeoutError, OSError) as exc:
        raise ClusterError(
            f"the Dask scheduler {address} has no worker that answers"
            + (f" within {timeout:g} s" if timeout is not None else "")
            + f" ({describe_failure(exc)})"
        ) from None
    pending: deque = deque()
    submitted = 0
    for b in range(spec.n_blocks):  # merged in block order: same as in-process
        while submitted < spec.n_blocks and len(pending) < IN_FLIGHT:
            pending.append(
                client.submit(run_block, remote_robot, spec, submitted, edges, worst, pure=False)
            )
            submitted += 1
        fut = pending.popleft()
        try:
            stats = _result(client, fut, timeout, address)
        except (CancelledError, KilledWorker, OSError) as exc:
            raise ClusterError(
                f"the Dask cluster at {address} lost block {b} of {spec.n_blocks} "
                f"({describe_failure(exc)})"
            ) from None
        total = total.merge(stats, worst)
        if progress is not None:
            progress(min(block_states, spec.count - b * block_states))
    return total


def _result(client, fut, timeout, address: str) -> SweepStats:
    """A block's result; every ``timeout`` s the scheduler must confirm it still has workers."""
    while True:
        try:
            return fut.result(timeout=timeout)
        except TimeoutError:  # computing, or nobody is left to compute
            try:
                workers = client.nthreads(callback_timeout=timeout)
            except (TimeoutError, OSError) as exc:
                raise ClusterError(
                    f"no answer from the Dask scheduler {address} within {timeout:g} s "
                    f"({describe_failure(exc)})"
                ) from None
            if not workers:
                raise ClusterError(
                    f"the Dask scheduler {address} has no workers left to compute on"
                ) from None


def describe_failure(exc: BaseException) -> str:
    """An exception as one line of at most 120 characters (for a cluster's failures)."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if len(text) <= 120 else text[:120] + "..."


def _radii(robot, Q, QD, chunk_size):
    """r* moving and at rest; the rest pass reuses M, G, J (only C and J_dot qd vanish)."""
    moving, static = np.empty(Q.shape[0]), np.empty(Q.shape[0])
    limits = {"tau_min": robot.tau_min, "tau_max": robot.tau_max, "facets": False}
    for start in range(0, Q.shape[0], chunk_size):
        rows = slice(start, start + chunk_size)
        terms = robot.batch_terms(Q[rows], QD[rows], check_input=False)
        moving[rows] = analyze_terms_batch(terms, **limits).radius
        at_rest = terms.replace(C=np.zeros_like(terms.C), jdot_qdot=np.zeros_like(terms.jdot_qdot))
        static[rows] = analyze_terms_batch(at_rest, **limits).radius
    return moving, static


def run_block(robot, spec: SweepSpec, block: int, edges, worst: int) -> SweepStats:
    """Statistics of block ``block`` of the sweep: its chunks, generated and merged in order.

    Safe to run in several threads on one robot (a :class:`~dynmanip.robot.Robot` keeps
    pinocchio's scratch space per thread), as Dask's threaded workers do.
    """
    stats = SweepStats.empty(np.asarray(edges), spec.n)
    first = block * spec.chunks_per_block
    for c in range(first, min(first + spec.chunks_per_block, spec.n_chunks)):
        ids, Q, QD = spec.chunk(c)
        moving, static = _radii(robot, Q, QD, spec.chunk_size)
        part = SweepStats.of_states(ids, Q, QD, moving, static, stats.edges, worst)
        stats = stats.merge(part, worst)
    return stats


def check_reductions(bins, worst, r_max) -> tuple[int, int]:
    """Validate the histogram and worst-state options of :func:`sweep`; returns (bins, worst)."""
    bins = check_count(
        "bins", bins, maximum=MAX_BINS, why="a histogram with more bars is unreadable"
    )
    worst = check_count(
        "worst", worst, minimum=0, maximum=MAX_WORST, why="a list, not a copy of the sweep"
    )
    if r_max is not None and not (math.isfinite(r_max) and r_max > 0):
        raise ValueError(f"r_max must be a positive number, got {r_max!r}")
    return int(bins), int(worst)


def _edges(robot, spec: SweepSpec, bins: int, r_max: float | None) -> NDArray[np.float64]:
    if r_max is None:  # from the first chunk: deterministic, the same for every executor
        _, Q, QD = spec.chunk(0)
        moving, static = _radii(robot, Q, QD, spec.chunk_size)
        top = float(max(moving.max(), static.max()))
        r_max = 1.25 * top if top > 0 else 1.0
    if not (math.isfinite(r_max) and r_max > 0):
        raise ValueError(f"r_max must be a positive number, got {r_max!r}")
    return np.linspace(0.0, float(r_max), int(bins) + 1)


def sweep(
    robot,
    *,
    grid: int | None = None,
    samples: int | None = None,
    seed: int = 0,
    speed: float = 1.0,
    direction: ArrayLike | None = None,
    bins: int = DEFAULT_BINS,
    r_max: float | None = None,
    worst: int = 10,
    chunk_size: int = DEFAULT_CHUNK_SIZE,
    chunks_per_block: int = 8,
    client=None,
    progress: Callable[[int], object] | None = None,
    timeout: float | None = None,
) -> SweepResult:
    """Distribution of r* with and without velocity over a grid or sample of joint positions.

    Parameters
    ----------
    robot : Robot
    grid : int, optional
        Points per joint of a cell-centred grid over the joint ranges (``grid ** n``
        states at the centres of equal cells; the limits themselves are not sampled).
    samples : int, optional
        Number of uniform samples within the joint ranges (give grid or samples).
        A sweep visits at most :data:`~dynmanip._validation.MAX_SWEEP_STATES`
        (10^10) states.
    seed : int, default 0
        Seed of the samples and sampled directions; recorded in the result.
    speed : float, default 1.0
        Joint-speed magnitude ``|qd|`` in rad/s.
    direction : (n,) array_like, optional
        Joint-space direction of ``qd`` (normalized); by default one uniformly
        random direction per state.
    bins : int, default 40
        Histogram bins over ``[0, r_max]``, at most ``MAX_BINS`` (10 000).
    r_max : float, optional
        Upper histogram edge in m/s^2; by default 1.25 times the largest r*
        of the first chunk.
    worst : int, default 10
        Number of worst states (smallest r* with velocity) to keep, at most
        ``MAX_WORST`` (100 000).
    chunk_size, chunks_per_block : int
        States per chunk (at most ``MAX_CHUNK_SIZE``, 100 000) and chunks per
        block (one task).
    client : distributed.Client, optional
        Run the blocks on this Dask cluster instead of in this process.
    progress : callable, optional
        Called with the number of states finished after each block.
    timeout : float, optional
        With ``client``: seconds to wait for any one answer from the cluster --
        a worker to join, the robot to be scattered, and, while a block is
        computing, the scheduler to confirm every ``timeout`` seconds that it
        still has workers (a block may compute for longer).  None waits as
        long as Dask's own defaults do.

    Returns
    -------
    SweepResult

    Raises
    ------
    ValueError
        For bad options (see :func:`sweep_spec`, :func:`check_reductions`).
    ClusterError
        When the cluster does not answer within ``timeout``, has or keeps no
        workers, or loses a block.

    Examples
    --------
    >>> from dynmanip.robot import chiacchio3
    >>> res = sweep(chiacchio3(), samples=500, seed=0, speed=1.0)
    >>> res.stats.count, bool(res.global_radius <= res.mean_radius)
    (500, True)
    """
    spec = sweep_spec(
        robot,
        grid=grid,
        samples=samples,
        seed=seed,
        speed=speed,
        direction=direction,
        chunk_size=chunk_size,
        chunks_per_block=chunks_per_block,
    )
    bins, worst = check_reductions(bins, worst, r_max)
    timeout = None if timeout is None else check_timeout("timeout", timeout)
    edges = _edges(robot, spec, bins, r_max)
    total = SweepStats.empty(edges, spec.n)
    block_states = spec.chunk_size * spec.chunks_per_block
    if client is None:
        scheduler = "in-process"
        for b in range(spec.n_blocks):
            total = total.merge(run_block(robot, spec, b, edges, worst), worst)
            if progress is not None:
                progress(min(block_states, spec.count - b * block_states))
    else:
        scheduler = str(client.scheduler.address)
        total = _on_cluster(client, robot, spec, edges, worst, total, progress, timeout)
    n = max(total.count, 1)
    return SweepResult(
        robot=robot.name,
        spec=spec,
        stats=total,
        global_radius=total.min_moving,
        global_radius_static=total.min_static,
        mean_radius=total.sum_moving / n,
        mean_radius_static=total.sum_static / n,
        scheduler=scheduler,
    )
