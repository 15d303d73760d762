"""Standard arms by name from example-robot-data: what they load, and the errors."""

from __future__ import annotations

import pickle
import xml.etree.ElementTree as ET
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest

import dynmanip.robot as robot_mod
from dynmanip.analysis import analyze
from dynmanip.cli import main
from dynmanip.robot import RobotModelError, describe_robots, load_robot, robot_names

ARMS = {
    # name: (n, frame, urdf below robots/)
    "panda": (7, "panda_hand_tcp", "panda_description/urdf/panda.urdf"),
    "ur5": (6, "tool0", "ur_description/urdf/ur5_robot.urdf"),
    "ur10": (6, "tool0", "ur_description/urdf/ur10_robot.urdf"),
    "xarm7": (7, "link_eef", "xarm_description/urdf/xarm7.urdf"),
}


def _urdf_efforts(path: Path) -> dict[str, float]:
    """Effort limits read from the URDF XML directly (not through pinocchio)."""
    out = {}
    for joint in ET.parse(path).getroot().iter("joint"):
        limit = joint.find("limit")
        if joint.get("type") in ("revolute", "continuous", "prismatic") and limit is not None:
            out[joint.get("name")] = float(limit.get("effort"))
    return out


@pytest.mark.parametrize("name", sorted(ARMS))
def test_arm_loads_with_urdf_limits_and_frame(name):
    n, frame, urdf = ARMS[name]
    arm = load_robot(name)
    assert (arm.name, arm.n, arm.m, arm.frame) == (name, n, 3, frame)
    efforts = _urdf_efforts(Path(robot_mod.example_robot_data_dir()) / urdf)
    np.testing.assert_array_equal(arm.tau_max, [efforts[j] for j in arm.joint_names])
    np.testing.assert_array_equal(arm.tau_min, -arm.tau_max)
    assert arm.gravity == pytest.approx(9.81)
    assert np.all(arm.q_min < arm.q_max)
    # the analysis runs and a rest state inside the limits has a positive radius
    q = 0.5 * (np.clip(arm.q_min, -np.pi, np.pi) + np.clip(arm.q_max, -np.pi, np.pi))
    assert analyze(arm, q).radius > 0


def test_panda_fingers_are_locked():
    arm = load_robot("panda")
    assert arm.joint_names == [f"panda_joint{i}" for i in range(1, 8)]
    assert not any("finger" in j for j in arm.joint_names)


def test_panda_gravity_torque_is_plausible():
    """Guards the URDF inertias and the -z gravity: joint 2 holds the arm out horizontally."""
    arm = load_robot("panda")
    G = arm.gravity_torque([0.0, np.pi / 2, 0.0, -0.1, 0.0, 0.1, 0.0])
    assert 20.0 < abs(G[1]) < 87.0
    assert abs(G[0]) < 1e-9  # the first axis is vertical
    assert arm.with_gravity(0.0).gravity_torque(np.zeros(7)) == pytest.approx(np.zeros(7))


def test_named_arm_pickles():
    arm = load_robot("ur5", gravity=3.7)
    back = pickle.loads(pickle.dumps(arm))
    assert (back.name, back.n, back.frame, back.gravity) == ("ur5", 6, "tool0", pytest.approx(3.7))
    q = np.linspace(-1, 1, 6)
    np.testing.assert_array_equal(back.mass_matrix(q), arm.mass_matrix(q))


def test_registry_lists_the_arms():
    assert {"chiacchio3", "panda", "ur5", "ur10", "xarm7"} <= set(robot_names())
    assert "[robots]" in describe_robots()["panda"]


def test_payload_is_refused_for_urdf_arms():
    with pytest.raises(RobotModelError, match="payload applies to the planar arms"):
        load_robot("panda", payload=1.0)


def test_missing_extra_gives_install_hint(monkeypatch):
    def not_installed(name):
        raise metadata.PackageNotFoundError(name)

    robot_mod.example_robot_data_dir.cache_clear()
    monkeypatch.setattr(metadata, "distribution", not_installed)
    monkeypatch.setitem(__import__("sys").modules, "example_robot_data", None)
    try:
        with pytest.raises(RobotModelError, match=r"pip install 'dynmanip\[robots\]'"):
            load_robot("panda")
    finally:
        robot_mod.example_robot_data_dir.cache_clear()


def test_cli_analyze_panda(capsys):
    assert main(["analyze", "--robot", "panda", "--q", "0,-0.5,0,-2,0,1.5,0.8", "--json"]) == 0
    out = capsys.readouterr().out
    assert '"robot": "panda"' in out


def test_cli_unknown_robot_one_line(capsys):
    assert main(["analyze", "--robot", "pandaa", "--q", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown robot 'pandaa'" in err[0] and "panda" in err[0]
