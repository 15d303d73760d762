"""The velocity-bias map: how joint velocity moves the acceleration polytope.

The paper closes with an open question: an analogue of the manipulability
ellipsoid "that describes the way arbitrary joint-space velocities are mapped
to displacements of the acceleration polytope", and suggests using Eq. (19)
for "a velocity threshold, below which velocity effects can be safely
ignored".  This subpackage answers it with exact, a priori quantities at a
configuration ``q``:

* **H_k(q)** (:func:`velocity_hessians`) -- the velocity bias of Eq. (6) is
  exactly a quadratic form in ``qd``: ``x_vel_k = qd^T H_k(q) qd``.  The
  polytope's *shape* (J M^-1 L) does not depend on ``qd``; velocity only
  translates it by ``x_vel``;
* **the tight beta(q)** of Eq. (19), certified (:func:`tight_beta`,
  :func:`velocity_map`), and the extreme displacements along a direction
  (:func:`directional_displacement`);
* **the velocity-bias set** ``{x_vel(qd) : |qd| <= v}`` (:func:`velocity_bias_set`);
* **the velocity-robust acceleration radius** r*(q, v), the safe speed and
  the zero speed (:func:`velocity_robustness`);
* :func:`velocity_analysis` -- all of it for a robot at q;
  :func:`robustness_along` -- the a priori bound against the a posteriori r*
  along any sequence of states.

Everything but :func:`velocity_hessians`, :func:`velocity_analysis` and
:func:`robustness_along` takes plain arrays.  The figures are in
:mod:`dynmanip.plotting` (``plot_velocity_bias_set``,
``plot_velocity_manipulability``, ``plot_robust_radius``).  See
``docs/velocity-map.md`` for the mathematics.  Units: ``H`` in m/s^2 per
(rad/s)^2 (or per unit of the scaled velocity when a ``qd_scale`` is used),
speeds in rad/s, accelerations in m/s^2.
"""

from ._along import RobustnessAlongStates, robustness_along
from ._analysis import VelocityAnalysis, velocity_analysis
from ._beta import (
    BETA_RTOL,
    DirectionalDisplacement,
    TightBeta,
    VelocityMap,
    directional_displacement,
    tight_beta,
    velocity_map,
)
from ._bias_set import VelocityBiasSet, velocity_bias_set
from ._hessians import (
    check_hessians,
    polarize_quadratic,
    scale_hessians,
    velocity_hessians,
    x_vel_from_hessians,
)
from ._robustness import (
    VelocityRobustness,
    robust_polygon,
    velocity_robustness,
)

__all__ = [
    "BETA_RTOL",
    "DirectionalDisplacement",
    "RobustnessAlongStates",
    "TightBeta",
    "VelocityAnalysis",
    "VelocityBiasSet",
    "VelocityMap",
    "VelocityRobustness",
    "check_hessians",
    "directional_displacement",
    "polarize_quadratic",
    "robust_polygon",
    "robustness_along",
    "scale_hessians",
    "tight_beta",
    "velocity_analysis",
    "velocity_bias_set",
    "velocity_hessians",
    "velocity_map",
    "velocity_robustness",
    "x_vel_from_hessians",
]
