"""Every URDF of example-robot-data loads and analyses, or is refused for a known reason.

The reasons are the short list in the README's robot section
(``REFUSALS`` below, in the same order); each refusal is one line.  The
fixed-base arms of the corpus are checked by name with their tool frames, so
a regression on a real arm cannot hide among the humanoids.
"""

from __future__ import annotations

import os
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from dynmanip import Robot, analyze
from dynmanip.robot import RobotModelError, example_robot_data_dir

ROOT = Path(example_robot_data_dir())
CORPUS = sorted(p.relative_to(ROOT).as_posix() for p in ROOT.rglob("*.urdf"))

REFUSALS = {
    "not a URDF": r"cannot parse URDF|has no <link>|not <robot>",
    "a number that does not parse": r"is not (a number|\d numbers|finite)",
    "an impossible inertial on a moving link": r"physically impossible inertial",
    "no effort limit (pass tau_limits)": r"no positive effort limit .*; pass tau_limits",
    "nothing moves": r"has no movable joints",
    "a floating or planar base (lock it)": r"analyses fixed-base arms",
    "a joint that moves no mass": r"move no mass",
    "a mimic joint pinocchio cannot model": r"mimic",
    "an unknown joint type": r"unknown joint type",
}

# The fixed-base arms of the corpus, their tool frames, and what to expect.
ARMS = {
    "panda_description/urdf/panda.urdf": ("panda_hand_tcp", ["panda_finger_joint1"], 7),
    "panda_description/urdf/panda_collision.urdf": ("panda_hand", ["panda_finger_joint1"], 7),
    "ur_description/urdf/ur3_robot.urdf": ("tool0", [], 6),
    "ur_description/urdf/ur3_joint_limited_robot.urdf": ("tool0", [], 6),
    "ur_description/urdf/ur3_gripper.urdf": ("tool0", [], 6),
    "ur_description/urdf/ur5_robot.urdf": ("tool0", [], 6),
    "ur_description/urdf/ur5_joint_limited_robot.urdf": ("tool0", [], 6),
    "ur_description/urdf/ur5_gripper.urdf": ("tool0", [], 6),
    "ur_description/urdf/ur10_robot.urdf": ("tool0", [], 6),
    "ur_description/urdf/ur10_joint_limited_robot.urdf": ("tool0", [], 6),
    "xarm_description/urdf/xarm7.urdf": ("link_eef", [], 7),
    "kinova_description/robots/kinova.urdf": ("j2s6s200_end_effector", [], 6),  # continuous
    "z1_description/urdf/z1.urdf": ("gripperStator", ["jointGripper"], 6),  # name clash
    "so_arm_description/urdf/so100.urdf": ("gripper", ["gripper"], 5),  # name clash, locked
    "so_arm_description/urdf/so101.urdf": ("gripper_link", ["gripper"], 5),
    "talos_data/robots/talos_left_arm.urdf": ("gripper_left_base_link", [], 7),
    "finger_edu_description/robots/finger_edu.urdf": ("finger_tip_link", [], 3),
}


def _refusal(message: str) -> str:
    assert "\n" not in message, message
    reasons = [name for name, pattern in REFUSALS.items() if re.search(pattern, message)]
    assert reasons, f"a refusal not in the documented list: {message}"
    return reasons[0]


def _deepest_link(path: Path) -> str:
    """The link at the end of the longest chain of movable joints (the corpus has no tool list)."""
    root = ET.parse(path).getroot()
    children: dict[str, list[tuple[str, bool]]] = {}
    for joint in root.findall("joint"):
        parent, child = joint.find("parent"), joint.find("child")
        if parent is None or child is None:
            continue
        moves = joint.get("type") not in ("fixed", None)
        children.setdefault(parent.get("link"), []).append((child.get("link"), moves))
    links = [link.get("name") for link in root.findall("link")]
    if not links:
        return "none"
    roots = set(links) - {c for kids in children.values() for c, _ in kids}

    def deepest(link: str) -> tuple[int, str]:
        best = (0, link)
        for child, moves in children.get(link, []):
            depth, tip = deepest(child)
            best = max(best, (depth + moves, tip))
        return best

    return max(deepest(r) for r in (roots or links))[1]


def _finite_analysis(robot, seed: int) -> None:
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(robot.q_min), robot.q_min, -np.pi)
    hi = np.where(np.isfinite(robot.q_max), robot.q_max, np.pi)
    for _ in range(2):
        q, qd = rng.uniform(lo, hi), rng.uniform(-1.0, 1.0, robot.n)
        result = analyze(robot, q, qd, direction=np.ones(robot.m))
        numbers = [result.radius, result.margin, *result.polytope.offsets, *result.ellipsoid.radii]
        assert np.isfinite(numbers).all(), (robot.name, q, qd)


@pytest.mark.parametrize("relpath", CORPUS)
def test_every_corpus_urdf_loads_and_analyses_or_is_refused_for_a_listed_reason(relpath):
    path = ROOT / relpath
    try:
        robot = Robot.from_urdf(path, _deepest_link(path))
    except RobotModelError as exc:
        _refusal(str(exc))  # one line, a documented reason
        return
    _finite_analysis(robot, seed=len(relpath))


def test_the_corpus_is_there():
    assert len(CORPUS) > 50 and set(ARMS) <= set(CORPUS)


@pytest.mark.parametrize("relpath", sorted(ARMS))
def test_the_fixed_base_arms_of_the_corpus_work(relpath):
    frame, locked, n = ARMS[relpath]
    robot = Robot.from_urdf(ROOT / relpath, frame, locked_joints=locked)
    assert robot.n == n and robot.frame == frame
    _finite_analysis(robot, seed=n)


@pytest.mark.parametrize(
    ("relpath", "reason"),
    [
        ("ur_description/urdf/ur3.urdf", "not a URDF"),  # an empty <robot>, left by xacro
        ("double_pendulum_description/urdf/double_pendulum.urdf", "no effort limit"),
    ],
)
def test_the_arms_that_are_refused_say_why(relpath, reason):
    with pytest.raises(RobotModelError) as info:
        Robot.from_urdf(ROOT / relpath, _deepest_link(ROOT / relpath))
    assert _refusal(str(info.value)).startswith(reason)


def test_a_refused_pendulum_loads_with_torque_limits():
    path = ROOT / "double_pendulum_description/urdf/double_pendulum_continuous.urdf"
    robot = Robot.from_urdf(path, _deepest_link(path), tau_limits=[5.0, 5.0])
    assert robot.n == 2 and np.isinf(robot.q_max).all()  # continuous joints: no limits
    _finite_analysis(robot, seed=2)


def test_paths_in_messages_are_the_users_own():
    # the loader repeats the path it was given; nothing else of this machine appears
    rel = os.path.relpath(ROOT / "ur_description/urdf/ur3.urdf")
    with pytest.raises(RobotModelError) as info:
        Robot.from_urdf(rel, "tool0")
    assert str(info.value).startswith(f"URDF {rel} has no <link>")
