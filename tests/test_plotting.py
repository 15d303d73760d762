"""Plot functions draw what they are given, return the axes, and never show."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pytest

from dynmanip import analyze, zonotope
from dynmanip.plotting import (
    axes_dim,
    new_axes,
    plot_arm,
    plot_ellipsoid,
    plot_point,
    plot_polytope,
    plot_vector,
    polytope_figure,
)


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


def test_plot_polytope_places_vertices_at_origin_plus_scale(arm):
    res = analyze(arm, [np.pi / 2, -np.pi / 2, -np.pi / 2], [1, 1, 1])
    ax = plot_polytope(res.polytope, origin=[0.8, 0.5], scale=0.02, label="P")
    (patch,) = ax.patches
    np.testing.assert_allclose(patch.get_xy()[:-1], [0.8, 0.5] + 0.02 * res.polytope.vertices)
    assert patch.get_label() == "P"
    xmin, xmax = ax.get_xlim()
    assert xmin <= 0.8 + 0.02 * res.polytope.vertices[:, 0].min()
    assert xmax >= 0.8 + 0.02 * res.polytope.vertices[:, 0].max()


def test_flat_polytope_is_drawn_as_a_segment():
    ax = plot_polytope(zonotope([[1.0], [1.0]]))
    assert not ax.patches and len(ax.lines) == 1
    np.testing.assert_allclose(np.abs(ax.lines[0].get_xydata()), 1.0)


def test_plot_ellipsoid_boundary_and_reuse_of_axes(arm):
    res = analyze(arm, [0.3, 0.4, 0.5])
    fig, ax = plt.subplots()
    out = plot_ellipsoid(res.ellipsoid, ax, facecolor="0.5")
    assert out is ax
    pts = ax.patches[0].get_xy()
    d = (pts - res.ellipsoid.center) @ res.ellipsoid.axes.T / res.ellipsoid.radii
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0, rtol=1e-9)


def test_arm_point_and_vector(arm):
    pts = arm.link_points([np.pi / 2, -np.pi / 2, -np.pi / 2])[:, :2]
    ax = plot_arm(pts)
    np.testing.assert_allclose(ax.lines[0].get_xydata(), pts, atol=1e-12)
    plot_point([0.8, 0.5], ax, label="ee")
    plot_vector([0.8, 0.5], [1.0, 0.0], ax, scale=0.1)
    assert ax.lines[-1].get_label() == "ee"
    arrows = [c for c in ax.get_children() if type(c).__name__ == "Annotation"]
    assert len(arrows) == 1
    np.testing.assert_allclose(arrows[0].xy, (0.9, 0.5))


def test_3d_polytope_draws_every_face(spatial4):
    res = analyze(spatial4, [0.1, 0.5, -0.8, 0.3], [0.5, -1, 1, 2])
    ax = plot_polytope(res.polytope)
    (coll,) = ax.collections
    ax.figure.canvas.draw()  # 3-D collections project their paths at draw time
    assert len(coll.get_paths()) == len(res.polytope.faces) == res.polytope.normals.shape[0]


def test_planar_link_points_draw_in_2d_and_save(arm, tmp_path):
    """link_points of a planar arm has a zero z column: 2-D axes, and savefig works
    with a polytope on them (it used to make 3-D axes and crash in savefig)."""
    q = [np.pi / 2, -np.pi / 2, -np.pi / 2]
    ax = plot_arm(arm.link_points(q))
    assert axes_dim(ax) == 2
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("x (m)", "y (m)")
    res = analyze(arm, q, [1, 1, 1])
    plot_polytope(res.polytope, ax, origin=res.terms.x, scale=0.02)
    ax.figure.savefig(tmp_path / "arm.png")


def test_dimension_mismatch_is_a_clear_error(arm, spatial4):
    res = analyze(arm, [0.3, 0.4, 0.5])
    with pytest.raises(ValueError, match="2-D but the axes are 3-D"):
        plot_polytope(res.polytope, new_axes(3))
    with pytest.raises(ValueError, match="3-D but the axes are 2-D"):
        plot_ellipsoid(analyze(spatial4, [0.1, 0.5, -0.8, 0.3]).ellipsoid, new_axes(2))
    with pytest.raises(ValueError, match="points are 3-D"):
        plot_arm(spatial4.link_points([0.1, 0.5, -0.8, 0.3]), new_axes(2))


def test_new_axes_are_labelled_in_the_units_drawn(arm):
    res = analyze(arm, [0.3, 0.4, 0.5])
    assert plot_polytope(res.polytope).get_xlabel() == "x acceleration (m/s$^2$)"
    assert plot_ellipsoid(res.ellipsoid, origin=[1, 0], scale=0.01).get_ylabel() == "y (m)"
    ax = plt.subplots()[1]
    ax.set_xlabel("mine")
    assert plot_polytope(res.polytope, ax).get_xlabel() == "mine"  # given axes are left alone


def test_3d_polytope_is_translucent_and_ellipsoid_and_arrows_have_labels(spatial4, tmp_path):
    res = analyze(spatial4, [0.1, 0.5, -0.8, 0.3], [0.5, -1, 1, 2])
    ax = plot_polytope(res.polytope, label="P")
    plot_ellipsoid(res.ellipsoid, ax, label="E")
    plot_vector(np.zeros(3), res.x_vel, ax, label="x_vel")
    assert ax.get_zlabel() == "z acceleration (m/s$^2$)"
    poly = ax.collections[0]
    assert np.all(poly.get_facecolor()[:, 3] < 0.5)  # the ellipsoid inside shows
    legend = ax.legend()
    assert [t.get_text() for t in legend.get_texts()] == ["P", "E", "x_vel"]
    ax.figure.savefig(tmp_path / "p3.png")


def test_polytope_figure_explains_every_element(spatial4, arm):
    for robot, q, names in ((spatial4, [0.1, 0.5, -0.8, 0.3], "xyz"), (arm, [0.3, 0.4, 0.5], "xy")):
        a = analyze(robot, q, np.ones(len(q)))
        fig = polytope_figure(a, names)
        labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
        assert labels[:3] == [
            "acceleration polytope (gravity + velocity)",
            "weighted ellipsoid (gravity + velocity)",
            "zero acceleration",
        ]
        assert labels[3].startswith("x_vel: ") and labels[4].startswith("x_grav: ")
        assert "m/s$^2$" in labels[3]


def test_velocity_figure_with_joint_speed_limits_does_not_say_rad_per_s():
    # Before: with --qd-limits the speeds are |qd / qd_limits|, and the figure said rad/s.
    import matplotlib.pyplot as plt

    from dynmanip.plotting import velocity_figure
    from dynmanip.robot import chiacchio3
    from dynmanip.velocity_map import velocity_analysis

    va = velocity_analysis(chiacchio3(), [1.5708, -1.5708, -1.5708], qd_scale=[2.0, 3.0, 5.0])
    fig = velocity_figure(va, 1.0)
    texts = [t for ax in fig.axes for t in (ax.get_title(), ax.get_xlabel(), ax.get_ylabel())]
    assert not [t for t in texts if "rad/s" in t], texts
    assert any("scaled units" in t for t in texts)
    plt.close(fig)


def test_plot_learning_curves_draws_median_and_range():
    import matplotlib

    matplotlib.use("Agg")
    from dynmanip.plotting import plot_learning_curves

    runs = [([10, 20, 30], [3.0, 2.0, 1.0]), ([10, 20], [5.0, 4.0]), ([15, 30], [1.0, 0.5])]
    ax = plot_learning_curves(runs, log=False)
    median = next(line for line in ax.lines if line.get_label() == "median")
    x, y = median.get_data()
    assert x[-1] == 30
    # At 30 rollouts: 1.0, 4.0 (carried forward) and 0.5 -> median 1.0.
    assert y[-1] == 1.0
    band = ax.collections[0].get_paths()[0].vertices
    assert band[:, 1].max() == 5.0 and band[:, 1].min() == 0.5
    assert ax.get_xlabel() == "rollouts" and ax.get_yscale() == "linear"
    with pytest.raises(ValueError, match="at least one run"):
        plot_learning_curves([])
