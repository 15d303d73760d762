"""What a sweep evaluates: the states, generated in chunks from ``(seed, chunk)`` alone."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import (
    MAX_CHUNK_SIZE,
    MAX_SWEEP_STATES,
    check_count,
    check_direction,
    check_number,
    format_count,
)
from ..analysis import DEFAULT_CHUNK_SIZE

__all__ = ["SweepSpec", "sweep_spec"]

_STATES_WHY = "about a week of computing on one core"

MAX_SEED = 2**128 - 1
"""Largest sweep seed: numpy's SeedSequence takes any integer, a message should not."""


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
            raise ValueError(
                f"grid must give at most {MAX_SWEEP_STATES:.0e} states ({_STATES_WHY}), got "
                f"{grid}^{robot.n} = {format_count(grid**robot.n)}; use samples="
            )
    if samples is not None:
        samples = check_count("samples", samples, maximum=MAX_SWEEP_STATES, why=_STATES_WHY)
    speed = check_number("speed", speed, minimum=0, unit="rad/s")
    # check_count, not int(): int(inf) would escape as an OverflowError
    seed = check_count("seed", seed, minimum=0, maximum=MAX_SEED, why="a 128-bit seed")
    chunk_size = check_count(
        "chunk_size", chunk_size, maximum=MAX_CHUNK_SIZE, why="about 10 kB of memory per state"
    )
    chunks_per_block = check_count(
        "chunks_per_block", chunks_per_block, maximum=MAX_SWEEP_STATES, why=_STATES_WHY
    )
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
