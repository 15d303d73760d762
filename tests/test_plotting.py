"""Plot functions draw what they are given, return the axes, and never show."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pytest

from dynmanip import analyze, zonotope
from dynmanip.plotting import plot_arm, plot_ellipsoid, plot_point, plot_polytope, plot_vector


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
