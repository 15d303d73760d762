"""Ellipsoids: radii are singular values, and the SVD route equals Eqs. (16)-(17)."""

from __future__ import annotations

import numpy as np
import pytest

from dynmanip import (
    dynamic_manipulability_ellipsoid,
    dynamics_terms,
    kinematic_ellipsoid,
    weighted_pseudoinverse,
    weighted_shape_matrix,
)


def _random_spd(rng, n):
    A = rng.normal(size=(n, n))
    return A @ A.T + n * np.eye(n)


@pytest.mark.parametrize(("m", "n"), [(2, 3), (3, 4), (2, 2), (3, 7)])
def test_radii_are_singular_values_of_J_Minv_L(m, n, rng):
    J = rng.normal(size=(m, n))
    M = _random_spd(rng, n)
    L = rng.uniform(1, 10, n)
    e = dynamic_manipulability_ellipsoid(J, M, L)
    A = J @ np.linalg.inv(M) @ np.diag(L)
    np.testing.assert_allclose(e.radii, np.linalg.svd(A, compute_uv=False), rtol=1e-12)
    np.testing.assert_allclose(e.axes @ e.axes.T, np.eye(m), atol=1e-12)
    # The shape matrix of Eq. (17) has the axes as eigenvectors and 1/r^2 as eigenvalues.
    N = weighted_shape_matrix(J, M, L)
    np.testing.assert_allclose(N @ e.axes.T, e.axes.T / e.radii**2, rtol=1e-9, atol=1e-12)


def test_weighted_pseudoinverse_is_a_right_inverse(rng):
    J = rng.normal(size=(2, 4))
    Q = _random_spd(rng, 4)
    np.testing.assert_allclose(J @ weighted_pseudoinverse(J, Q), np.eye(2), atol=1e-12)


def test_boundary_points_map_unit_sphere(rng):
    J = rng.normal(size=(2, 3))
    M = _random_spd(rng, 3)
    e = dynamic_manipulability_ellipsoid(J, M, [1, 2, 3], x_bias=[1.0, -2.0])
    pts = e.boundary(50)
    N = weighted_shape_matrix(J, M, [1, 2, 3])
    d = pts - e.center
    np.testing.assert_allclose(np.einsum("ij,jk,ik->i", d, N, d), 1.0, rtol=1e-9)
    assert e.contains(e.center) and not e.contains(e.center + 1.01 * e.radii[0] * e.axes[0])


def test_gravity_only_ellipsoid_is_centred_on_x_grav(arm):
    t = dynamics_terms(arm, [np.pi / 2, -np.pi / 2, -np.pi / 2], [1, 1, 1])
    e = dynamic_manipulability_ellipsoid(t.J, t.M, arm.tau_limits, x_bias=t.x_grav)
    np.testing.assert_allclose(e.center, t.x_grav)


def test_singular_configuration_gives_zero_radius(arm):
    t = dynamics_terms(arm, [0.3, 0.0, 0.0], [0, 0, 0])
    e = dynamic_manipulability_ellipsoid(t.J, t.M, arm.tau_limits)
    assert e.radii[1] == pytest.approx(0.0, abs=1e-9)
    k = kinematic_ellipsoid(t.J)
    assert k.radii[1] == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(k.radii[0], np.linalg.norm(t.J, 2))


def test_a_stack_is_refused_by_name_for_one_ellipsoid():
    # Regression: a stacked J (N, m, n) ended in "too many values to unpack".
    J, M = np.ones((2, 2, 3)), np.stack([np.eye(3)] * 2)
    with pytest.raises(ValueError, match=r"J must have shape \(m, n\) for one ellipsoid"):
        dynamic_manipulability_ellipsoid(J, M, [1.0, 1.0, 1.0])
