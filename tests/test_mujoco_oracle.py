"""MuJoCo, an independent physics engine, against dynmanip on every named arm (issue 10).

MuJoCo reads the same URDF files with its own parser (geometry stripped,
inertials kept exactly, no armature, damping or friction; see
``tests/_mujoco.py``) or the paper's rods as MJCF, and computes with its own
algorithms M (``mj_fullM``), C + G (``qfrc_bias``), the task Jacobian
(``mj_jacSite``), J_dot qd (``mj_jacDot``) and, from its forward dynamics at
zero torque, the biases x_vel and x_grav.  Everything must agree with
``dynmanip.analyze`` to 1e-9 relative at seeded states.

The mutation tests change one number in what MuJoCo is given -- a 1 % heavier
Panda finger (0.15 g), a task frame moved by 0.1 mm -- and check that the
same comparison then fails, and fails only in the terms that depend on it.
"""

from __future__ import annotations

import numpy as np
import pytest

from _mujoco import GRAVITY, ORACLE_ARMS, UrdfArm, build, relative_error
from dynmanip.analysis import analyze
from dynmanip.robot import example_robot_data_dir, load_robot, robot_names

RTOL = 1e-9
"""Largest norm-relative difference between MuJoCo and dynmanip, for every term."""

STATES = 4
"""Seeded random states per arm."""

KINEMATIC = ("J", "jdot_qdot", "x")
DYNAMIC = ("M", "C", "G", "CG")
BIASES = ("x_vel", "x_grav")
TERMS = DYNAMIC + KINEMATIC + BIASES


def _states(robot, seed: int):
    """``STATES`` states inside the joint limits (clipped to +-pi), speeds of order 1 rad/s."""
    rng = np.random.default_rng([20261212, seed])
    lo, hi = np.clip(robot.q_min, -np.pi, np.pi), np.clip(robot.q_max, -np.pi, np.pi)
    return [(rng.uniform(lo, hi), rng.normal(size=robot.n)) for _ in range(STATES)]


def _mujoco_arm(name: str, robot, **mutation):
    arm = ORACLE_ARMS[name]
    robots_dir = example_robot_data_dir() if isinstance(arm, UrdfArm) else None
    return build(arm, robot.joint_names, robots_dir, axes=robot.axes, **mutation)


def worst_errors(robot, oracle, states) -> dict[str, float]:
    """The largest relative error of each term over ``states``, dynmanip against MuJoCo."""
    worst = dict.fromkeys(TERMS, 0.0)
    for q, qd in states:
        res = analyze(robot, q, qd)
        t = res.terms
        ours = {key: getattr(t, key) for key in DYNAMIC + KINEMATIC if key != "CG"}
        ours.update(CG=t.C + t.G, x_vel=res.x_vel, x_grav=res.x_grav)
        theirs = oracle.terms(q, qd)
        for key in TERMS:
            worst[key] = max(worst[key], relative_error(ours[key], theirs[key]))
    return worst


@pytest.fixture(scope="module", params=robot_names())
def named(request):
    """(name, dynmanip robot, MuJoCo model, seeded states) for each named arm."""
    name = request.param
    robot = load_robot(name)
    return name, robot, _mujoco_arm(name, robot), _states(robot, robot_names().index(name))


def test_the_oracle_describes_every_named_arm():
    assert set(ORACLE_ARMS) == set(robot_names()), "describe a new named arm in tests/_mujoco.py"


def test_the_oracle_arm_is_the_catalog_arm(named):
    """Same task frame, task axes, gravity and joint count as dynmanip's robot."""
    name, robot, oracle, _ = named
    arm = ORACLE_ARMS[name]
    assert (robot.frame, robot.axes, robot.n) == (arm.frame, arm.axes, oracle.model.nv)
    assert robot.gravity == pytest.approx(GRAVITY, rel=1e-15)
    np.testing.assert_array_equal(oracle.model.opt.gravity, arm.gravity)


def test_mujoco_agrees_with_dynmanip(named):
    name, robot, oracle, states = named
    worst = worst_errors(robot, oracle, states)
    bad = {k: f"{v:.1e}" for k, v in worst.items() if not v <= RTOL}
    assert not bad, f"{name}: MuJoCo and dynmanip differ beyond {RTOL:g} in {bad}"


SIX_AXES = "x,y,z,rx,ry,rz"


@pytest.mark.parametrize("name", robot_names())
def test_mujoco_agrees_on_the_full_six_component_task(name):
    """Issue 11: the angular rows of J and J_dot qd (classical = spatial there), the
    orientation as a rotation vector, and the 6-D biases, against MuJoCo's jacr, jacDot
    and site_xmat."""
    robot = load_robot(name, axes=SIX_AXES)
    assert robot.task_axes == ("x", "y", "z", "rx", "ry", "rz")
    oracle = _mujoco_arm(name, robot)
    worst = worst_errors(robot, oracle, _states(robot, 7))
    bad = {k: f"{v:.1e}" for k, v in worst.items() if not v <= RTOL}
    assert not bad, f"{name}: MuJoCo and dynmanip differ beyond {RTOL:g} in {bad}"


def test_the_six_component_comparison_fails_for_a_mutated_frame():
    """On the angular task the comparison still catches a 1 % heavier link (the angular
    biases are compared, not carried), while a task site moved by 1 cm changes nothing:
    every point of a rigid body has the same angular velocity and acceleration."""
    robot = load_robot("panda", axes="rx,ry,rz")
    oracle = _mujoco_arm("panda", robot, mass_scale={MASS_MUTATIONS["panda"]: 1.01})
    worst = worst_errors(robot, oracle, _states(robot, 8))
    assert min(worst[k] for k in BIASES) > 100 * RTOL, worst
    moved = _mujoco_arm("panda", robot, frame_offset=(1e-2, 0.0, 0.0))
    assert max(worst_errors(robot, moved, _states(robot, 8))[k] for k in KINEMATIC) <= RTOL


# The mutations: each must break exactly the terms that depend on it.
MASS_MUTATIONS = {
    "panda": "panda_leftfinger",  # 15 g on a locked finger
    "chiacchio3": "link3",
    "ur5": "wrist_3_link",
    "ur10": "wrist_3_link",
    "xarm7": "link7",
}


@pytest.mark.parametrize("name", sorted(MASS_MUTATIONS))
def test_comparison_fails_for_a_one_percent_heavier_link(name):
    robot = load_robot(name)
    oracle = _mujoco_arm(name, robot, mass_scale={MASS_MUTATIONS[name]: 1.01})
    worst = worst_errors(robot, oracle, _states(robot, 99))
    assert min(worst[k] for k in DYNAMIC + BIASES) > 100 * RTOL, worst
    assert max(worst[k] for k in KINEMATIC) <= RTOL, worst  # geometry is untouched


@pytest.mark.parametrize("name", robot_names())
def test_comparison_fails_for_a_task_frame_moved_by_a_tenth_of_a_millimetre(name):
    robot = load_robot(name)
    oracle = _mujoco_arm(name, robot, frame_offset=(1e-4, 1e-4, 0.0))
    worst = worst_errors(robot, oracle, _states(robot, 99))
    assert min(worst[k] for k in KINEMATIC + BIASES) > 100 * RTOL, worst
    assert max(worst[k] for k in DYNAMIC) <= RTOL, worst  # joint-space dynamics are untouched
