"""dynmanip: velocity-dependent dynamic manipulability of serial arms.

How well can a manipulator accelerate its end-effector while it is moving?
dynmanip computes, at any state (q, qd) of any serial arm, the dynamics terms
M, C, G, J and J_dot qd, the acceleration biases x_vel and x_grav, the exact
acceleration polytope (a zonotope), Chiacchio's weighted dynamic
manipulability ellipsoid, the acceleration radius and directional
capabilities, following Rosenstein & Grupen, "Velocity-Dependent Dynamic
Manipulability".

Naming conventions (fixed across the package): ``q, qd, qdd`` joint
positions/velocities/accelerations; ``tau`` torques; ``tau_limits`` symmetric
limits or the keyword-only pair ``tau_min=, tau_max=``; ``J, M`` in that
order; ``x_vel, x_grav, x_bias`` accelerations biases; ``jdot_qdot`` the
J_dot qd term.
"""

from .analysis import (
    CapabilityAnalysis,
    DirectionalCapability,
    VelocitySweep,
    analyze,
    analyze_terms,
    velocity_sweep,
)
from .batch import BatchAnalysis, analyze_batch
from .capability import (
    AccelerationPolytope,
    acceleration_polytope,
    acceleration_radius,
    directional_capability,
    distance_to_polytope,
    empirical_beta,
    signed_margin,
)
from .dynamics import DynamicsTerms, dynamics_terms, gravity_bias, velocity_bias
from .ellipsoid import (
    Ellipsoid,
    dynamic_manipulability_ellipsoid,
    kinematic_ellipsoid,
    weighted_pseudoinverse,
    weighted_shape_matrix,
)
from .robot import Robot, RobotModelError, chiacchio3, load_robot, planar_chain, robot_names
from .zonotope import Zonotope, zonotope

__version__ = "0.1.0"

__all__ = [
    "AccelerationPolytope",
    "BatchAnalysis",
    "CapabilityAnalysis",
    "DirectionalCapability",
    "DynamicsTerms",
    "Ellipsoid",
    "Robot",
    "VelocitySweep",
    "RobotModelError",
    "Zonotope",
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
]
