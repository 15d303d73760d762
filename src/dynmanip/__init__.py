"""dynmanip: velocity-dependent dynamic manipulability of serial arms.

How well can a manipulator accelerate its end-effector while it is moving?
dynmanip computes, at any state (q, qd) of any serial arm, the dynamics terms
M, C, G, J and J_dot qd, the acceleration biases x_vel and x_grav, the exact
acceleration polytope (a zonotope), Chiacchio's weighted dynamic
manipulability ellipsoid, the acceleration radius and directional
capabilities, following Rosenstein & Grupen, "Velocity-Dependent Dynamic
Manipulability".

The names below are the flat face of the package; the concepts live in
subpackages with faces of their own, imported when first used:
:mod:`dynmanip.robot`, :mod:`dynmanip.zonotope`, :mod:`dynmanip.analysis`,
:mod:`dynmanip.velocity_map`, :mod:`dynmanip.redundancy`, :mod:`dynmanip.lift`,
:mod:`dynmanip.plotting`, :mod:`dynmanip.studies` (``dynmanip.plotting``
works after ``import dynmanip``).

Naming conventions (fixed across the package): ``q, qd, qdd`` joint
positions/velocities/accelerations; ``tau`` torques; ``tau_limits`` symmetric
limits or the keyword-only pair ``tau_min=, tau_max=``; ``J, M`` in that
order; ``x_vel, x_grav, x_bias`` acceleration biases; ``jdot_qdot`` the
J_dot qd term.
"""

import importlib

from .analysis import (
    BatchAnalysis,
    CapabilityAnalysis,
    DirectionalCapability,
    VelocitySweep,
    analyze,
    analyze_batch,
    analyze_terms,
    iter_analyze_batch,
    velocity_sweep,
)
from .capability import (
    AccelerationPolytope,
    acceleration_polytope,
    acceleration_radius,
    directional_capability,
    distance_to_polytope,
    empirical_beta,
    signed_margin,
)
from .dynamics import BatchTerms, DynamicsTerms, dynamics_terms, gravity_bias, velocity_bias
from .ellipsoid import (
    Ellipsoid,
    dynamic_manipulability_ellipsoid,
    kinematic_ellipsoid,
    weighted_pseudoinverse,
    weighted_shape_matrix,
)
from .robot import (
    PlanarChain,
    Robot,
    RobotModel,
    RobotModelError,
    chiacchio3,
    load_robot,
    planar_chain,
    robot_names,
)
from .zonotope import Zonotope, ZonotopeBatch, zonotope, zonotope_batch

__version__ = "0.1.0"

__all__ = [
    "AccelerationPolytope",
    "BatchAnalysis",
    "BatchTerms",
    "CapabilityAnalysis",
    "DirectionalCapability",
    "DynamicsTerms",
    "Ellipsoid",
    "PlanarChain",
    "Robot",
    "RobotModel",
    "RobotModelError",
    "VelocitySweep",
    "Zonotope",
    "ZonotopeBatch",
    "acceleration_polytope",
    "acceleration_radius",
    "analyze",
    "analyze_batch",
    "analyze_terms",
    "chiacchio3",
    "directional_capability",
    "distance_to_polytope",
    "dynamic_manipulability_ellipsoid",
    "dynamics_terms",
    "empirical_beta",
    "gravity_bias",
    "iter_analyze_batch",
    "kinematic_ellipsoid",
    "load_robot",
    "planar_chain",
    "robot_names",
    "signed_margin",
    "velocity_bias",
    "velocity_sweep",
    "weighted_pseudoinverse",
    "weighted_shape_matrix",
    "zonotope",
    "zonotope_batch",
]

_SUBPACKAGES = (
    "analysis",
    "capability",
    "dynamics",
    "ellipsoid",
    "lift",
    "plotting",
    "redundancy",
    "report",
    "robot",
    "simulation",
    "states",
    "studies",
    "sweep",
    "velocity_map",
    "zonotope",
)


def __getattr__(name: str):
    # Subpackages on first use (PEP 562): "import dynmanip" stays cheap, and
    # dynmanip.plotting works without "import dynmanip.plotting".
    if name in _SUBPACKAGES:
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_SUBPACKAGES))
