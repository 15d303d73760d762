"""Finite inputs give finite answers or a clear refusal: never inf or NaN printed as a result.

Issue 10, items 14-16.  The geometry computes with accelerations up to
``capability.ACCELERATION_RANGE`` (1e100 m/s^2); beyond it the input that put
the polytope there is named.  Directions of any length are directions.  Text,
booleans and complex numbers are not joint angles.
"""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

import dynmanip as dm
from dynmanip.cli import main
from dynmanip.robot import chiacchio3

Q = "0.3,0.5,-0.4"


def _cli_error(capsys, *args) -> str:
    code = main(list(args))
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1 and "Warning" not in err, err
    return err


def _finite_leaves(obj) -> list:
    """Every number in a JSON document (None stands for a non-finite one)."""
    if isinstance(obj, dict):
        return [v for x in obj.values() for v in _finite_leaves(x)]
    if isinstance(obj, list):
        return [v for x in obj for v in _finite_leaves(x)]
    return [obj] if obj is None or isinstance(obj, float | int) else []


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--qd", "1e100,1e100,1e100"], "--qd is too large: the velocity bias x_vel reaches"),
        (["--qd", "1e150,0,0"], "--qd is too large"),
        (["--tau-limits", "1e308,1e308,1e308"], "the torque limits are too large"),
        (["--tau-limits", "1e200,1e200,1e200"], "the torque limits are too large"),
        (["--gravity", "1e308"], "--gravity is too large: the gravity torque G overflows"),
        (["--gravity", "1e200"], "--gravity is too large: the gravity bias x_grav reaches"),
        (["--direction", "0,0"], "--direction must be a non-zero vector"),
    ],
)
def test_inputs_beyond_the_range_are_refused_in_one_line(capsys, args, message):
    # Before: margin -inf (null in JSON), r* 0 from overflowed generators, NaN ellipsoids,
    # "qd is too large ... at qd = [0, 0, 0]" for gravity, and numpy warnings on stderr.
    err = _cli_error(capsys, "analyze", "--q", Q, *args)
    assert message in err


def test_speed_beyond_the_range_is_refused(capsys):
    # Before: "robust radius nan".
    err = _cli_error(capsys, "velocity", "--q", Q, "--speed", "1e308")
    assert "--speed is too large" in err
    assert main(["velocity", "--q", Q, "--speed", "1e40"]) == 0
    assert "nan" not in capsys.readouterr().out


def test_large_but_representable_inputs_give_finite_json(capsys):
    assert (
        main(["analyze", "--q", Q, "--qd", "1e40,1e40,1e40", "--direction", "1,0", "--json"]) == 0
    )
    doc = json.loads(capsys.readouterr().out)
    assert doc.pop("task_scale") is None  # null by design: no weights were given
    assert None not in _finite_leaves(doc)
    assert doc["radius"] == 0.0 and doc["margin"] < -1e70  # far outside, and says by how much


@pytest.mark.parametrize("scale", [1e308, 1e-320, 3.0])
def test_a_direction_of_any_length_is_a_direction(scale):
    # Before: [1e308, 1e308] normalised to [0, 0] ("non-zero vector, got [0.0, 0.0]") and
    # [1e-13, 0] was refused as zero.
    arm = chiacchio3()
    want = dm.analyze(arm, [1, 2, 0.5], direction=[1, 1]).directional
    got = dm.analyze(arm, [1, 2, 0.5], direction=[scale, scale]).directional
    np.testing.assert_allclose(got.direction, want.direction, rtol=1e-15)
    assert got.max == pytest.approx(want.max, rel=1e-14)


def test_a_tiny_mass_matrix_is_refused_not_flattened():
    # Before: a "rank-2 polytope with no facets".
    J = np.array([[1.0, 0.2, 0.1], [0.0, 1.0, 0.3]])
    with pytest.raises(ValueError, match="torque limits are too large for this mass matrix"):
        dm.acceleration_polytope(J, np.eye(3) * 1e-300, [1, 1, 1])
    with pytest.raises(ValueError, match="torque limits are too large for this mass matrix"):
        dm.dynamic_manipulability_ellipsoid(J, np.eye(3) * 1e-300, [1, 1, 1])
    with pytest.raises(ValueError, match="torque limits are too large"):
        dm.dynamic_manipulability_ellipsoid(J, np.eye(3), [1e308] * 3)


def _numbers(result) -> np.ndarray:
    parts = [
        result.radius,
        result.margin,
        result.polytope.offsets.ravel(),
        result.polytope.vertices.ravel(),
        result.ellipsoid.radii,
        result.terms.x_vel,
        result.terms.x_grav,
    ]
    if result.directional is not None and result.directional.max is not None:
        parts.append(result.directional.max)
    return np.concatenate([np.ravel(p) for p in parts])


@pytest.mark.parametrize("quantity", ["qd", "tau", "gravity"])
def test_every_magnitude_gives_finite_numbers_or_a_value_error(quantity):
    """A log scan over 10^-300 ... 10^300: each answer is finite, or a ValueError, and silent."""
    arm = chiacchio3()
    q, direction = np.array([1.0, 2.0, 0.5]), [1.0, -1.0]
    outcomes = []
    for exponent in range(-300, 301, 15):
        scale = 10.0**exponent
        robot, qd = arm, np.array([0.7, -0.4, 1.1])
        if quantity == "qd":
            qd = qd * scale
        elif quantity == "tau":
            robot = arm.with_limits(tau_limits=arm.tau_limits * scale)
        else:
            robot = arm.with_gravity(scale)
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # numpy's own warnings too, not only dynmanip's
            try:
                result = dm.analyze(robot, q, qd, direction=direction)
            except ValueError as exc:
                kind = "2 too large" if "too large" in str(exc) else "0 too small"
                assert "too small" in str(exc) or kind == "2 too large", str(exc)
                outcomes.append(kind)
                continue
        assert np.isfinite(_numbers(result)).all(), (quantity, scale)
        outcomes.append("1 finite")
    # answers inside the range, refusals at its ends (tiny torque limits too: the polytope
    # would underflow to a point), and one crossing at each end
    assert "1 finite" in outcomes and outcomes[-1] == "2 too large"
    assert outcomes == sorted(outcomes)


# --------------------------------------------------------------- what is a number
ARM = chiacchio3()


@pytest.mark.parametrize(
    ("q", "message"),
    [
        (["1", "2", "0.5"], "q must be numeric, got text"),
        (np.array([1 + 1j, 2, 0.5]), "q must be real, got complex numbers"),
        ([True, False, True], "q must be numeric, got booleans"),
        ([1.0, None, 0.5], "q must be numeric"),
        ([[1.0, 2.0], [0.5]], "q must be numeric"),
    ],
)
def test_joint_angles_are_real_numbers(q, message):
    # Before: strings were read as numbers and the imaginary part was dropped with a warning.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ValueError, match=message):
            dm.analyze(ARM, q)


def test_real_numbers_in_python_objects_are_numbers():
    from fractions import Fraction

    got = dm.analyze(ARM, [Fraction(1), Fraction(2), Fraction(1, 2)]).radius
    assert got == dm.analyze(ARM, [1.0, 2.0, 0.5]).radius


@pytest.mark.parametrize("value", ["9.81", True, 1j, float("nan")])
def test_scalar_options_are_numbers(value):
    with pytest.raises(ValueError, match="gravity must be a finite non-negative number"):
        ARM.with_gravity(value)


def test_a_jacobian_without_rows_is_refused():
    with pytest.raises(ValueError, match="J must have at least one row"):
        dm.acceleration_polytope(np.zeros((0, 3)), np.eye(3), [1, 1, 1])
    with pytest.raises(ValueError, match="J must have at least one row"):
        dm.dynamics.torque_to_acceleration(np.zeros((2, 0, 3)), np.stack([np.eye(3)] * 2))
