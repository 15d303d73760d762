"""The compiled common case of 3-D tasks equals the numpy kernel, and hands it every other state.

``dynmanip.analysis._kernel.evaluate`` runs ``_compiled.evaluate_generic`` on a
3-D task stack and gives the states it flags (degenerate polytopes, zero
acceleration outside, a refused mass matrix, out of range) to
``evaluate_general``, the numpy kernel of every case.  These tests hold the
two to each other on seeded states of real arms, on every flagged case, mixed
in one stack, and on random terms (hypothesis).
"""

from __future__ import annotations

import importlib
import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dynmanip import analyze_batch
from dynmanip.actuators import actuator_model
from dynmanip.dynamics import BatchTerms
from dynmanip.robot import load_robot, planar_chain

kernel = importlib.import_module("dynmanip.analysis._kernel")
compiled = kernel.load_compiled()
pytestmark = pytest.mark.skipif(compiled is None, reason="numba is not importable here")

FIELDS = ("x_vel", "x_grav", "x_bias", "x_fric", "ellipsoid_axes", "ellipsoid_radii", "margin")
POLYTOPE = ("center", "generators", "normals", "offsets", "facet_count", "rank", "generic")


def _scale(a):
    return max(1.0, float(np.nanmax(np.abs(a), initial=0.0)))


def assert_same(a, b, rtol=1e-12):
    """Two Evaluations equal to ``rtol`` of each array's largest entry (NaN where NaN)."""
    for name in FIELDS + ("directional",):
        x, y = getattr(a, name), getattr(b, name)
        if x is None or y is None:
            assert x is None and y is None, name
            continue
        np.testing.assert_allclose(x, y, rtol=0, atol=rtol * _scale(y), err_msg=name)
    for name in POLYTOPE + ("tolerance",):
        x, y = getattr(a.polytopes, name), getattr(b.polytopes, name)
        np.testing.assert_allclose(x, y, rtol=0, atol=rtol * _scale(y), err_msg=name)


def _states(robot, count, seed, speed=1.0):
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(robot.q_min), robot.q_min, -np.pi)
    hi = np.where(np.isfinite(robot.q_max), robot.q_max, np.pi)
    Q = rng.uniform(lo, hi, (count, robot.n))
    QD = rng.normal(size=(count, robot.n)) * speed
    return Q, QD


def _both(terms, lo, hi, direction=None, friction=None):
    args = dict(tau_friction=friction)
    fast = kernel.evaluate(terms, lo, hi, direction, **args)
    slow = kernel.evaluate_general(terms, lo, hi, direction, **args)
    return fast, slow


@pytest.mark.parametrize("name", ["panda", "ur5", "xarm7"])
def test_real_arms_agree_with_the_numpy_kernel(name):
    robot = load_robot(name)
    Q, QD = _states(robot, 400, seed=11, speed=2.0)
    terms = robot.batch_terms(Q, QD)
    flags = compiled.evaluate_generic(
        terms.M, terms.J, terms.C, terms.G, terms.jdot_qdot, robot.tau_min, robot.tau_max
    ).flag
    assert np.mean(flags == 0) > 0.5  # the common case is common
    fast, slow = _both(terms, robot.tau_min, robot.tau_max, direction=np.array([0.0, 0.6, 0.8]))
    assert_same(fast, slow)


def test_every_flagged_case_in_one_stack_is_the_numpy_kernels():
    """Generic, rank-deficient, zero acceleration outside and three joints (padded facets)."""
    panda = load_robot("panda")
    Q, QD = _states(panda, 6, seed=2)
    Q[1] = 0.0  # the upright posture: J M^-1 L of rank 2 at most? (flagged whatever it is)
    QD[1] = 0.0
    QD[2] *= 40.0  # fast: zero acceleration leaves the polytope
    terms = panda.batch_terms(Q, QD)
    out = compiled.evaluate_generic(
        terms.M, terms.J, terms.C, terms.G, terms.jdot_qdot, panda.tau_min, panda.tau_max
    )
    assert out.flag[0] == 0 and out.flag[2] == 7 and out.other >= 1
    assert_same(*_both(terms, panda.tau_min, panda.tau_max, direction=np.array([1.0, 0, 0])))


def test_parallel_generators_and_a_flat_polytope():
    """A planar chain in xyz: its polytope is flat (rank 2), its generators coplanar."""
    arm = planar_chain([1.0, 0.8, 0.5, 0.3], [3.0, 2.0, 1.0, 0.5], tau_limits=[40, 30, 10, 5])
    terms = arm.batch_terms(*_states(arm, 5, seed=4))
    J = np.concatenate([terms.J, np.zeros((5, 1, arm.n))], axis=1)  # z = 0 for every torque
    pad = np.zeros((5, 1))
    flat = terms.replace(
        J=J,
        jdot_qdot=np.concatenate([terms.jdot_qdot, pad], 1),
        x=np.concatenate([terms.x, pad], 1),
    )
    out = compiled.evaluate_generic(
        flat.M, flat.J, flat.C, flat.G, flat.jdot_qdot, arm.tau_min, arm.tau_max
    )
    assert (out.flag == 4).all()
    fast, slow = _both(flat, arm.tau_min, arm.tau_max)
    assert_same(fast, slow)
    assert (fast.polytopes.rank == 2).all()
    # two generators exactly parallel: a diagonal M and a doubled column of J
    J = terms.J.copy()
    J3 = np.stack([J[:, 0], J[:, 1], np.ones((5, arm.n))], axis=1)
    J3[:, :, 1] = 2.0 * J3[:, :, 0]
    M = np.broadcast_to(np.diag([2.0, 1.0, 0.5, 0.25]), terms.M.shape).copy()
    par = terms.replace(J=J3, M=M, jdot_qdot=np.zeros((5, 3)), x=np.zeros((5, 3)))
    out = compiled.evaluate_generic(
        par.M, par.J, par.C, par.G, par.jdot_qdot, arm.tau_min, arm.tau_max
    )
    assert (out.flag == 5).all()
    assert_same(*_both(par, arm.tau_min, arm.tau_max))


def test_three_joints_pad_the_facets_as_the_numpy_kernel_does():
    arm = planar_chain([1.0, 0.7, 0.4], [2.0, 1.0, 0.5], tau_limits=[30, 15, 5], axes="x,y,rz")
    terms = arm.batch_terms(*_states(arm, 8, seed=5))
    lo, hi = arm.tau_min, arm.tau_max
    fast, slow = _both(terms, lo, hi)
    assert fast.polytopes.normals.shape == slow.polytopes.normals.shape == (8, 8, 3)
    assert_same(fast, slow)


def test_asymmetric_per_state_limits_and_friction():
    panda = load_robot("panda")
    Q, QD = _states(panda, 50, seed=6, speed=1.5)
    act = actuator_model(
        panda.n, no_load_speed=np.full(7, 4.0), viscous=np.full(7, 0.3), coulomb=np.full(7, 0.5)
    )
    lo, hi = act.limits(QD, -panda.tau_max, 0.5 * panda.tau_max)
    terms = panda.batch_terms(Q, QD)
    assert_same(*_both(terms, lo, hi, friction=act.friction(QD)))
    # and through the public API: one limit row for all states, the other per state
    a = analyze_batch(panda.with_limits(tau_min=-panda.tau_max, tau_max=0.5 * panda.tau_max), Q, QD)
    assert np.isfinite(a.radius).all()


@pytest.mark.parametrize("broken", ["M", "J", "C", "G", "jdot_qdot", "asymmetric"])
def test_a_refused_state_is_named_as_the_numpy_kernel_names_it(broken):
    panda = load_robot("panda")
    terms = panda.batch_terms(*_states(panda, 4, seed=8))
    values = getattr(terms, "M" if broken == "asymmetric" else broken).copy()
    if broken == "asymmetric":
        values[2, 0, 1] += 1.0
    else:
        values[2] = np.inf
    bad = terms.replace(**{"M" if broken == "asymmetric" else broken: values})
    with pytest.raises(ValueError) as general:
        kernel.evaluate_general(bad, panda.tau_min, panda.tau_max)
    with pytest.raises(ValueError) as fast:
        kernel.evaluate(bad, panda.tau_min, panda.tau_max)
    assert str(fast.value) == str(general.value) and "state 2" in str(fast.value)


def test_one_state_and_the_empty_stack():
    panda = load_robot("panda")
    terms = panda.batch_terms(*_states(panda, 3, seed=9))
    one = terms[1:2]
    assert_same(*_both(one, panda.tau_min, panda.tau_max))
    empty = terms[:0]
    fast = kernel.evaluate(empty, panda.tau_min, panda.tau_max)
    assert fast.margin.shape == (0,) and fast.polytopes.normals.shape == (0, 42, 3)


def _spd(rng, n):
    A = rng.normal(size=(n, n))
    return A @ A.T + n * np.eye(n) * rng.uniform(0.05, 2.0)


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(3, 9),
    bias=st.floats(0.0, 30.0),
)
def test_random_terms_agree(seed, n, bias):
    """Random SPD M, J, C, G and limits: every state equals the numpy kernel's, flagged or not."""
    rng = np.random.default_rng(seed)
    N = 6
    M = np.stack([_spd(rng, n) for _ in range(N)])
    terms = BatchTerms(
        q=np.zeros((N, n)),
        qd=np.zeros((N, n)),
        M=M,
        C=rng.normal(size=(N, n)) * bias,
        G=rng.normal(size=(N, n)) * bias,
        J=rng.normal(size=(N, 3, n)),
        jdot_qdot=rng.normal(size=(N, 3)) * bias,
        x=np.zeros((N, 3)),
    )
    hi = rng.uniform(1.0, 50.0, n)
    lo = -hi * rng.uniform(0.2, 1.0, n)
    fast, slow = _both(terms, lo, hi, direction=np.array([0.0, 0.0, 1.0]))
    assert_same(fast, slow, rtol=1e-11)


def _run(code: str, policy: str | None) -> str:
    env = {k: v for k, v in os.environ.items() if k != "DYNMANIP_COMPILED"}
    if policy is not None:
        env["DYNMANIP_COMPILED"] = policy
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    return out.stdout.split()


_POLICY_SCRIPT = """
import sys
import numpy as np
import dynmanip as dm
arm = dm.load_robot("panda")
dm.analyze(arm, np.full(7, 0.3), np.ones(7))
print("numba" in sys.modules)
rng = np.random.default_rng(0)
dm.analyze_batch(arm, rng.uniform(-1, 1, (3000, 7)), rng.normal(size=(3000, 7)))
print("numba" in sys.modules)
"""


@pytest.mark.parametrize(
    "policy, loaded",
    [
        (None, ["False", "True"]),  # auto: not for one state, once 2048 states have run
        ("auto", ["False", "True"]),
        ("1", ["True", "True"]),
        ("always", ["True", "True"]),
        ("0", ["False", "False"]),
        ("never", ["False", "False"]),
    ],
)
def test_the_policy_decides_when_the_compiled_kernel_loads(policy, loaded):
    assert _run(_POLICY_SCRIPT, policy) == loaded


def test_a_policy_is_one_of_three():
    with pytest.raises(ValueError, match="auto, always, never"):
        kernel.compiled_policy("fast")
    assert kernel.compiled_policy() == "always"  # the suite's (conftest.py)


def test_a_tolerance_is_read_at_every_call_not_baked_into_the_cache(monkeypatch):
    """numba caches machine code across processes: the tolerances must not be baked into it."""
    capability = importlib.import_module("dynmanip.capability")
    panda = load_robot("panda")
    terms = panda.batch_terms(*_states(panda, 3, seed=12))
    monkeypatch.setattr(capability, "ACCELERATION_RANGE", 1.0)  # every polytope is out of range
    with pytest.raises(ValueError) as general:
        kernel.evaluate_general(terms, panda.tau_min, panda.tau_max)
    with pytest.raises(ValueError) as fast:
        kernel.evaluate(terms, panda.tau_min, panda.tau_max)
    assert str(fast.value) == str(general.value)


def test_huge_generators_keep_their_singular_values():
    """Entries near 1e80 (inside ACCELERATION_RANGE): the Jacobi rotations must not overflow."""
    rng = np.random.default_rng(13)
    N, n = 3, 7
    terms = BatchTerms(
        q=np.zeros((N, n)),
        qd=np.zeros((N, n)),
        M=np.broadcast_to(np.eye(n), (N, n, n)).copy(),
        C=np.zeros((N, n)),
        G=np.zeros((N, n)),
        J=rng.normal(size=(N, 3, n)),
        jdot_qdot=np.zeros((N, 3)),
        x=np.zeros((N, 3)),
    )
    hi = np.full(n, 1e80)
    fast, slow = _both(terms, -hi, hi)
    assert_same(fast, slow)


def test_a_repeated_radius_has_the_same_ellipsoid_whatever_its_basis():
    """Equal singular values: the radii agree, and the axes span the same subspaces."""
    J = np.array([[1.0, 0, 0, 1], [0, 1.0, 0, 2], [0, 0, 1.0, 3]])
    terms = BatchTerms(
        q=np.zeros((1, 4)),
        qd=np.zeros((1, 4)),
        M=np.eye(4)[None],
        C=np.zeros((1, 4)),
        G=np.zeros((1, 4)),
        J=J[None],
        jdot_qdot=np.zeros((1, 3)),
        x=np.zeros((1, 3)),
    )
    fast, slow = _both(terms, -np.ones(4), np.ones(4))
    np.testing.assert_allclose(fast.ellipsoid_radii, slow.ellipsoid_radii, atol=1e-14)
    a, b = fast.ellipsoid_axes[0], slow.ellipsoid_axes[0]
    np.testing.assert_allclose(a @ a.T, np.eye(3), atol=1e-14)
    np.testing.assert_allclose(a[0], b[0], atol=1e-14)  # the single radius: the same axis
    np.testing.assert_allclose(a[1:].T @ a[1:], b[1:].T @ b[1:], atol=1e-14)  # the pair's plane


_NO_CACHE_SCRIPT = """
import warnings
import numba.core.caching as caching
caching.CacheImpl._locator_classes = []  # nowhere to write numba's cache
import numpy as np
import dynmanip as dm
from dynmanip.analysis import _kernel
_kernel.compiled_policy("always")
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    r = dm.analyze(dm.load_robot("panda"), np.full(7, 0.3), np.ones(7))
print(round(r.radius, 6), _kernel.load_compiled() is None)
print(any("compiled kernel is unavailable" in str(w.message) for w in caught))
"""


def test_numba_without_a_cache_falls_back_to_numpy_with_a_warning():
    panda = load_robot("panda")
    want = kernel.evaluate_general(
        panda.batch_terms(np.full((1, 7), 0.3), np.ones((1, 7))), panda.tau_min, panda.tau_max
    )
    radius, missing, warned = _run(_NO_CACHE_SCRIPT, None)
    assert float(radius) == pytest.approx(float(want.margin[0]), abs=1e-6)
    assert missing == "True" and warned == "True"


def test_an_unknown_policy_in_the_environment_is_auto_with_a_warning():
    code = (
        "import warnings; warnings.simplefilter('error')\n"
        "from dynmanip.analysis import _kernel\n"
        "try:\n    _kernel.compiled_policy()\nexcept RuntimeWarning as w:\n    print('warned', w)\n"
    )
    out = _run(code, "fast")
    assert out[0] == "warned" and "DYNMANIP_COMPILED='fast'" in " ".join(out)
    assert _run(
        "from dynmanip.analysis import _kernel; print(_kernel.compiled_policy())", "off"
    ) == ["never"]
