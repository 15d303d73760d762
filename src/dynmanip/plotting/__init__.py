"""Figures: every drawing of dynmanip, from the primitives to the paper's figures.

Compute modules return data; the functions here draw it.  The primitives take
``ax=None`` (a new figure's axes is created then), draw, and return the axes;
the figure builders return a matplotlib figure.  None calls ``plt.show()`` or
saves a file: :func:`dynmanip.report.save_figure` saves a figure beside its data.

* primitives: :func:`plot_arm`, :func:`plot_polytope`, :func:`plot_ellipsoid`,
  :func:`plot_vector`, :func:`plot_point`, :func:`new_axes`, :func:`axes_dim`;
* the velocity-bias map: :func:`plot_velocity_bias_set`,
  :func:`plot_velocity_manipulability`, :func:`plot_robust_radius`;
* the paper's figures: :func:`figure1` ... :func:`figure6`, with the panels
  :func:`plot_posture_panel` and :func:`plot_capability_sweep` and the
  animation :func:`animate_lift`, and the lift search's :func:`plot_learning_curves`;
* the command-line tools' figures: :func:`capability_vs_time_figure`,
  :func:`polytope_figure`, :func:`radius_histogram_figure`,
  :func:`velocity_figure`.
"""

from ._lift import (
    animate_lift,
    figure5,
    frame_scale,
    lift_frame_scales,
    lift_scale,
    plot_learning_curves,
)
from ._paper import (
    figure1,
    figure2,
    figure3,
    figure4,
    figure6,
    plot_capability_sweep,
    plot_posture_panel,
)
from ._primitives import (
    ELLIPSOID_GRAVITY_FACE,
    POLYTOPE_FACE,
    axes_dim,
    new_axes,
    plot_arm,
    plot_ellipsoid,
    plot_point,
    plot_polytope,
    plot_vector,
)
from ._series import capability_vs_time_figure, polytope_figure, radius_histogram_figure
from ._velocity_map import (
    bias_set_study_figure,
    plot_bias_set_panel,
    plot_robust_radius,
    plot_velocity_bias_set,
    plot_velocity_manipulability,
    robust_radius_along_figure,
    robust_radius_sweep_figure,
    velocity_figure,
)

__all__ = [
    "ELLIPSOID_GRAVITY_FACE",
    "POLYTOPE_FACE",
    "animate_lift",
    "axes_dim",
    "bias_set_study_figure",
    "capability_vs_time_figure",
    "figure1",
    "figure2",
    "figure3",
    "figure4",
    "figure5",
    "figure6",
    "frame_scale",
    "lift_frame_scales",
    "lift_scale",
    "new_axes",
    "plot_arm",
    "plot_bias_set_panel",
    "plot_capability_sweep",
    "plot_ellipsoid",
    "plot_learning_curves",
    "plot_point",
    "plot_polytope",
    "plot_posture_panel",
    "plot_robust_radius",
    "plot_vector",
    "plot_velocity_bias_set",
    "plot_velocity_manipulability",
    "polytope_figure",
    "radius_histogram_figure",
    "robust_radius_along_figure",
    "robust_radius_sweep_figure",
    "velocity_figure",
]
