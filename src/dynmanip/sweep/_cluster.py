"""Running a sweep's blocks on a Dask cluster, and saying plainly when the cluster fails.

:func:`on_cluster` submits numbered blocks at most :data:`IN_FLIGHT` ahead of the
one being merged and merges their results in block order (the same merges, in
the same order, as the in-process run).  Every wait is bounded by ``timeout``:
a scheduler that stops answering, a cluster without workers and lost work end
in :class:`ClusterError`, one line, instead of a hang or a traceback.
"""

from __future__ import annotations

from collections import deque

__all__ = ["IN_FLIGHT", "ClusterError", "describe_failure", "on_cluster"]

IN_FLIGHT = 64
"""Blocks submitted to a Dask cluster ahead of the one being merged: enough to keep a
large cluster busy, few enough that 10^10 states do not mean 300 000 futures at once."""


class ClusterError(RuntimeError):
    """The Dask cluster did not answer in time, has or kept no workers, or lost the work."""


def on_cluster(client, run_block, robot, spec, edges, worst, total, progress, timeout):
    """Run ``run_block(robot, spec, b, edges, worst)`` for every block on ``client``, at most
    :data:`IN_FLIGHT` ahead, merging the results into ``total`` in block order.

    The robot is scattered once to every worker; each task gets a block number and
    returns one reduced statistics object (``total.merge(stats, worst)``).  With
    ``timeout`` no wait lasts longer than that without an answer.

    Raises
    ------
    ClusterError
        When no worker answers, the scheduler stops answering, or work is lost.
    """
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


def _result(client, fut, timeout, address: str):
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
