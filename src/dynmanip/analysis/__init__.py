"""The capability analysis: everything the paper computes, at one state or N states.

* :func:`analyze` -- one state (q, qd) of a robot, a :class:`CapabilityAnalysis`
  with the polytope's vertices and facets, three ellipsoids, r*, the margin
  and the directional capability;
* :func:`analyze_batch` / :func:`iter_analyze_batch` -- N states, a
  :class:`BatchAnalysis` of arrays (packed facets);
* :func:`analyze_terms` / :func:`analyze_terms_batch` -- the same from
  dynamics terms you computed yourself;
* :func:`velocity_sweep` -- along a ray of joint velocities (the paper's Fig. 2).

All of them run one kernel (``_kernel.evaluate``) on a stack of states.
"""

from ._api import (
    DEFAULT_CHUNK_SIZE,
    analyze,
    analyze_batch,
    analyze_terms,
    analyze_terms_batch,
    iter_analyze_batch,
)
from ._results import BatchAnalysis, CapabilityAnalysis, DirectionalCapability
from ._velocity_sweep import VelocitySweep, velocity_sweep

__all__ = [
    "DEFAULT_CHUNK_SIZE",
    "BatchAnalysis",
    "CapabilityAnalysis",
    "DirectionalCapability",
    "VelocitySweep",
    "analyze",
    "analyze_batch",
    "analyze_terms",
    "analyze_terms_batch",
    "iter_analyze_batch",
    "velocity_sweep",
]
