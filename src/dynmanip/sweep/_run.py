"""Running a sweep: one block of states, the blocks in this process or on a cluster."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import MAX_BINS, MAX_WORST, check_count, check_timeout
from ..analysis import DEFAULT_CHUNK_SIZE, analyze_terms_batch
from ..robot import actuators_of, require_radius
from ._cluster import on_cluster
from ._spec import SweepSpec, sweep_spec
from ._stats import SweepResult, SweepStats

__all__ = ["DEFAULT_BINS", "check_reductions", "run_block", "sweep"]

DEFAULT_BINS = 40


def _radii(robot, Q, QD, chunk_size):
    """r* moving and at rest; the rest pass reuses M, G, J (only C and J_dot qd vanish)."""
    moving, static = np.empty(Q.shape[0]), np.empty(Q.shape[0])
    limits = {
        "tau_min": robot.tau_min,
        "tau_max": robot.tau_max,
        "facets": False,
        "task_scale": require_radius(robot, "sweep").scale,
        "actuators": actuators_of(robot),  # torque-speed lines and friction at each qd
    }
    for start in range(0, Q.shape[0], chunk_size):
        rows = slice(start, start + chunk_size)
        terms = robot.batch_terms(Q[rows], QD[rows], check_input=False)
        moving[rows] = analyze_terms_batch(terms, **limits).radius
        at_rest = terms.replace(
            qd=np.zeros_like(terms.qd),
            C=np.zeros_like(terms.C),
            jdot_qdot=np.zeros_like(terms.jdot_qdot),
        )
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
    units = require_radius(robot, "sweep")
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
        total = on_cluster(client, run_block, robot, spec, edges, worst, total, progress, timeout)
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
        task_axes=tuple(robot.task_axes),
        task_scale=None if units.scale is None else tuple(float(w) for w in units.scale),
    )
