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

from ._cluster import IN_FLIGHT, ClusterError, describe_failure
from ._run import DEFAULT_BINS, check_reductions, run_block, sweep
from ._spec import SweepSpec, sweep_spec
from ._stats import SweepResult, SweepStats

__all__ = [
    "ClusterError",
    "IN_FLIGHT",
    "DEFAULT_BINS",
    "describe_failure",
    "SweepSpec",
    "SweepStats",
    "SweepResult",
    "check_reductions",
    "run_block",
    "sweep",
    "sweep_spec",
]
