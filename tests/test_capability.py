"""r*, signed margin and directional capability against linear programs and closed forms."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from _reference import lp_directional, lp_distance, lp_radius
from dynmanip import (
    acceleration_polytope,
    acceleration_radius,
    directional_capability,
    empirical_beta,
    signed_margin,
    zonotope,
)


@pytest.mark.parametrize("m", [2, 3])
def test_radius_and_margin_match_lp(m, rng):
    inside = outside = 0
    for _ in range(40):
        G = rng.normal(size=(m, 4))
        c = rng.normal(scale=1.5, size=m)
        z = zonotope(G, c)
        r = acceleration_radius(z)
        assert r == pytest.approx(lp_radius(G, c), abs=1e-9)
        margin = signed_margin(z)
        if r > 0:
            inside += 1
            assert margin == pytest.approx(r, abs=1e-12)
        else:
            outside += 1
            assert margin == pytest.approx(-lp_distance(G, c, np.zeros(m)), abs=1e-7)
    assert inside and outside  # both branches exercised


@pytest.mark.parametrize("m", [2, 3])
def test_directional_matches_lp(m, rng):
    misses = hits = 0
    for _ in range(40):
        G = rng.normal(size=(m, 4))
        c = rng.normal(scale=2.0, size=m)
        d = rng.normal(size=m)
        ours = directional_capability(zonotope(G, c), d)
        ref = lp_directional(G, c, d)
        if ref is None:
            misses += 1
            assert ours is None
        else:
            hits += 1
            assert ours == pytest.approx(ref, abs=1e-8)
    assert misses and hits


def test_closed_forms_on_a_box():
    square = zonotope(np.diag([2.0, 1.0]))
    assert acceleration_radius(square) == 1.0
    assert directional_capability(square, [1, 0]) == 2.0
    assert directional_capability(square, [0, -5]) == 1.0
    assert directional_capability(square, [2, 1]) == pytest.approx(np.hypot(2, 1))
    shifted = zonotope(np.eye(2), [3.0, 0.0])
    assert acceleration_radius(shifted) == 0.0
    assert signed_margin(shifted) == pytest.approx(-2.0)
    assert signed_margin(zonotope(np.eye(2), [3.0, 4.0])) == pytest.approx(-np.hypot(2, 3))
    # The line along -x meets the square only behind the origin: t in [-4, -2].
    assert directional_capability(shifted, [-1, 0]) == pytest.approx(-2.0)
    assert directional_capability(shifted, [0, 1]) is None


def test_flat_polytope_has_zero_radius_and_defined_direction():
    seg = zonotope([[1.0], [0.0]], [0.0, 0.0])
    assert acceleration_radius(seg) == 0.0
    assert signed_margin(seg) == 0.0
    assert directional_capability(seg, [1, 0]) == pytest.approx(1.0)
    assert directional_capability(seg, [0, 1]) == pytest.approx(0.0)
    off = zonotope([[1.0], [0.0]], [0.0, 1.0])
    assert signed_margin(off) == pytest.approx(-1.0)
    assert directional_capability(off, [1, 0]) is None


def test_singular_jacobian_gives_flat_polytope(arm):
    # q2 = q3 = 0: the arm is straight and J has rank 1.
    from dynmanip import analyze

    res = analyze(arm, [0.4, 0.0, 0.0], [0.0, 0.0, 0.0], direction=[1.0, 0.0])
    assert res.polytope.rank == 1 and res.polytope.is_flat
    assert res.radius == 0.0
    assert res.ellipsoid.radii[1] == pytest.approx(0.0, abs=1e-9)
    assert res.directional is not None


small = st.floats(-5, 5, allow_nan=False, allow_infinity=False)


@settings(max_examples=80, deadline=None)
@given(G=arrays(np.float64, (2, 3), elements=small), c=arrays(np.float64, (2,), elements=small))
def test_ball_of_radius_r_fits_and_directional_point_is_on_boundary(G, c):
    z = zonotope(G, c)
    r = acceleration_radius(z)
    if r > 0:
        for angle in np.linspace(0, 2 * np.pi, 12, endpoint=False):
            u = np.array([np.cos(angle), np.sin(angle)])
            assert z.contains(0.999999 * r * u)
            t = directional_capability(z, u)
            assert t is not None and t >= r - 1e-9
            assert z.contains(t * u) and not z.contains((t + 1e-6 * (1 + abs(t))) * u, atol=0)


def test_acceleration_polytope_validates_inputs():
    J, M = np.eye(2), np.eye(2)
    with pytest.raises(ValueError, match="tau_limits must be positive"):
        acceleration_polytope(J, M, [1.0, 0.0])
    with pytest.raises(ValueError, match="tau_limits must have 2"):
        acceleration_polytope(J, M, [1.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="tau_max must exceed tau_min"):
        acceleration_polytope(J, M, tau_min=[1, 1], tau_max=[1, 2])
    with pytest.raises(ValueError, match="not both"):
        acceleration_polytope(J, M, [1, 1], tau_min=[-1, -1], tau_max=[1, 1])
    with pytest.raises(ValueError, match="J must have shape"):
        acceleration_polytope(np.eye(3), M, [1, 1])
    with pytest.raises(ValueError, match="M must contain only finite"):
        acceleration_polytope(J, [[np.nan, 0], [0, 1]], [1, 1])
    with pytest.raises(ValueError, match="M must be symmetric"):
        acceleration_polytope(J, [[1.0, 5.0], [0.0, 1.0]], [1, 1])
    with pytest.raises(ValueError, match="M must be positive definite"):
        acceleration_polytope(J, [[1.0, 1.0], [1.0, 1.0]], [1, 1])
    with pytest.raises(ValueError, match="direction must be a non-zero"):
        directional_capability(zonotope(np.eye(2)), [0, 0])


def test_empirical_beta():
    qd = np.array([[1.0, 1.0], [2.0, 2.0]])
    x_vel = np.array([[1.0, 0.0], [4.0, 0.0]])
    assert empirical_beta(x_vel, qd) == pytest.approx(0.5)
    with pytest.raises(ValueError, match="non-zero"):
        empirical_beta([[0.0, 0.0]], [[0.0, 0.0]])
