"""URDF fidelity: a file is read faithfully or refused with one line naming the problem.

Each case edits ``tests/data/spatial4.urdf`` (a small spatial arm) in one place
and checks what a user gets.  The reference for the supported features is an
equivalent model built another way: a ``continuous`` joint against the same
joint written as ``revolute``; a mimic joint against the unconstrained arm
mapped through ``q_full = S q + offset``; a locked floating base against the
fixed-base file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dynmanip import Robot, analyze
from dynmanip.cli import main
from dynmanip.robot import RobotModelError

DATA = Path(__file__).parent / "data"
SPATIAL4 = (DATA / "spatial4.urdf").read_text()


def _urdf(tmp_path, *edits: tuple[str, str], text: str = SPATIAL4, name: str = "arm.urdf"):
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / name
    path.write_text(text)
    return path


def _terms(robot, q, qd):
    t = robot.batch_terms(q[None], qd[None])
    return t.M[0], t.C[0], t.G[0], t.J[0], t.jdot_qdot[0], t.x[0]


def _states(rng, n, count=5):
    return [(rng.uniform(-1.5, 1.5, n), rng.uniform(-2, 2, n)) for _ in range(count)]


def _one_line_cli_error(capsys, *args) -> str:
    code = main(list(args))
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1, err
    return err


# --------------------------------------------------------------- numbers that do not parse
@pytest.mark.parametrize(
    ("old", "new", "where"),
    [
        ('<mass value="2.5"/>', '<mass value="1,5"/>', "link 'upper_arm'"),
        ('<mass value="2.5"/>', '<mass value="2.5kg"/>', "link 'upper_arm'"),
        ('<mass value="2.5"/>', '<mass value="nan"/>', "link 'upper_arm'"),
        ('ixx="0.055"', 'ixx="inf"', "link 'upper_arm'"),
        ('ixx="0.055"', 'ixx="1_0"', "link 'upper_arm'"),
        # pinocchio drops the whole <inertial> for these two, silently
        ('<mass value="2.5"/>', '<mass value="2.5 "/>', "link 'upper_arm'"),
        ('<mass value="2.5"/>', '<mass value="\uff12.\uff15"/>', "link 'upper_arm'"),
        ('<origin xyz="0 0 0.5" rpy="0 0 0"/>', '<origin xyz="0 0.5" rpy="0 0 0"/>', "'elbow'"),
        ('effort="30"', 'effort="30Nm"', "joint 'elbow'"),
        ('<axis xyz="1 0 0"/>', '<axis xyz="0 0 0"/>', "joint 'wrist'"),
    ],
)
def test_a_number_that_does_not_parse_is_refused_not_zeroed(tmp_path, capsys, old, new, where):
    # Before: pinocchio read "1,5" or "2.5kg" as a massless link and the analysis went on.
    path = _urdf(tmp_path, (old, new))
    with pytest.raises(RobotModelError, match=where) as info:
        Robot.from_urdf(path, "tool")
    assert "\n" not in str(info.value)
    err = _one_line_cli_error(
        capsys, "analyze", "--urdf", str(path), "--frame", "tool", "--q", "0,0,0,0"
    )
    assert where in err


def test_a_clean_file_gives_the_numbers_pinocchio_gives_it(rng, spatial4):
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(DATA / "spatial4.urdf"))
    data = model.createData()
    for q, qd in _states(rng, 4):
        M, C, G, *_ = _terms(spatial4, q, qd)
        # batch_terms runs crba in the world convention, which fills all of M
        np.testing.assert_array_equal(M, pin.crba(model, data, q, pin.Convention.WORLD))
        np.testing.assert_allclose(C + G, pin.rnea(model, data, q, qd, np.zeros(4)), rtol=1e-14)


# --------------------------------------------------------------- impossible inertias
TRIANGLE = ('iyy="0.054" iyz="0.0005" izz="0.004"', 'iyy="0.054" iyz="0.0005" izz="0.2"')
INDEFINITE = ('ixy="0.001"', 'ixy="0.08"')


@pytest.mark.parametrize(
    ("edit", "why"), [(TRIANGLE, "triangle inequality"), (INDEFINITE, "not positive semi-definite")]
)
def test_an_impossible_inertia_is_refused_unless_allowed(tmp_path, capsys, edit, why):
    path = _urdf(tmp_path, edit)
    with pytest.raises(RobotModelError, match=f"link 'upper_arm'.*{why}.*allow_invalid_inertia"):
        Robot.from_urdf(path, "tool")
    err = _one_line_cli_error(
        capsys, "analyze", "--urdf", str(path), "--frame", "tool", "--q", "0,0,0,0"
    )
    assert "--allow-invalid-inertia" in err
    robot = Robot.from_urdf(path, "tool", allow_invalid_inertia=True)
    assert robot.n == 4
    assert (
        main(
            [
                "analyze",
                "--urdf",
                str(path),
                "--frame",
                "tool",
                "--q",
                "0,0,0,0",
                "--allow-invalid-inertia",
            ]
        )
        == 0
    )
    capsys.readouterr()


def test_a_negative_mass_is_always_refused(tmp_path):
    path = _urdf(tmp_path, ('<mass value="2.5"/>', '<mass value="-2.5"/>'))
    with pytest.raises(RobotModelError, match="negative mass"):
        Robot.from_urdf(path, "tool", allow_invalid_inertia=True)


def test_an_impossible_inertia_of_a_link_that_never_moves_does_not_matter(tmp_path, rng, spatial4):
    # the base link is fixed to the world: its inertial changes no term of the dynamics
    path = _urdf(
        tmp_path,
        (
            '<link name="base"/>',
            '<link name="base"><inertial><mass value="1"/>'
            '<inertia ixx="0" iyy="0" izz="1"/></inertial></link>',
        ),
    )
    robot = Robot.from_urdf(path, "tool")
    for q, qd in _states(rng, 4, 2):
        for ours, ref in zip(_terms(robot, q, qd), _terms(spatial4, q, qd)):
            np.testing.assert_array_equal(ours, ref)


# --------------------------------------------------------------- continuous joints
CONTINUOUS = (
    '<joint name="yaw" type="revolute">',
    '<joint name="yaw" type="continuous">',
)


def test_a_continuous_joint_is_an_unbounded_revolute_joint(tmp_path, rng, spatial4):
    # Before: refused, because pinocchio gives it two position coordinates (cos, sin).
    robot = Robot.from_urdf(_urdf(tmp_path, CONTINUOUS), "tool")
    assert robot.n == 4 and robot.q_min[0] == -np.inf and robot.q_max[0] == np.inf
    np.testing.assert_array_equal(robot.q_min[1:], spatial4.q_min[1:])
    np.testing.assert_array_equal(robot.tau_max, spatial4.tau_max)
    for q, qd in _states(rng, 4):
        q[0] = 7.5  # beyond the revolute twin's limits: angle in, angle out
        for ours, ref in zip(_terms(robot, q, qd), _terms(spatial4, q, qd)):
            np.testing.assert_allclose(ours, ref, rtol=1e-13, atol=1e-13)


def test_a_continuous_joint_without_limit_element_asks_for_torque_limits(tmp_path):
    path = _urdf(
        tmp_path,
        CONTINUOUS,
        ('<limit lower="-2.9" upper="2.9" effort="80" velocity="2.5"/>', ""),
    )
    with pytest.raises(RobotModelError, match=r"no positive effort limit for joints \['yaw'\]"):
        Robot.from_urdf(path, "tool")
    assert Robot.from_urdf(path, "tool", tau_limits=[80, 60, 30, 8]).n == 4


# --------------------------------------------------------------- mimic joints
MIMIC = (
    '<limit lower="-3.0" upper="3.0" effort="8" velocity="4.0"/>',
    '<limit lower="-3.0" upper="3.0" effort="8" velocity="4.0"/>'
    '<mimic joint="elbow" multiplier="0.5" offset="0.2"/>',
)


def test_a_mimic_joint_follows_its_leader(tmp_path, rng, spatial4):
    # Before: the wrist was an independent fourth joint.
    robot = Robot.from_urdf(_urdf(tmp_path, MIMIC), "tool")
    assert robot.n == 3 and robot.joint_names == ["yaw", "shoulder", "elbow"]
    np.testing.assert_array_equal(robot.tau_max, spatial4.tau_max[:3])
    S = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [0, 0, 0.5]])  # q_full = S q + offset
    offset = np.array([0, 0, 0, 0.2])
    for q, qd in _states(rng, 3):
        M, C, G, J, jdq, x = _terms(robot, q, qd)
        Mf, Cf, Gf, Jf, jdqf, xf = _terms(spatial4, S @ q + offset, S @ qd)
        np.testing.assert_allclose(M, S.T @ Mf @ S, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(C, S.T @ Cf, rtol=1e-12, atol=1e-13)
        np.testing.assert_allclose(G, S.T @ Gf, rtol=1e-12, atol=1e-13)
        np.testing.assert_allclose(J, Jf @ S, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(jdq, jdqf, rtol=1e-12, atol=1e-13)
        np.testing.assert_allclose(x, xf, rtol=1e-12, atol=1e-14)


def test_locking_a_leader_locks_its_followers_and_a_follower_alone_is_refused(tmp_path):
    path = _urdf(tmp_path, MIMIC)
    assert Robot.from_urdf(path, "tool", locked_joints=["elbow"]).joint_names == ["yaw", "shoulder"]
    with pytest.raises(RobotModelError, match="cannot lock 'wrist' alone: it mimics 'elbow'"):
        Robot.from_urdf(path, "tool", locked_joints=["wrist"])


def test_a_mimic_of_a_joint_that_does_not_exist_is_refused(tmp_path):
    edit = (MIMIC[0], MIMIC[1].replace('joint="elbow"', 'joint="knee"'))
    with pytest.raises(RobotModelError, match="joint 'wrist' mimics 'knee', which is not a joint"):
        Robot.from_urdf(_urdf(tmp_path, edit), "tool")


# --------------------------------------------------------------- a link and a joint share a name
def _forearm_named_wrist(tmp_path):
    return _urdf(
        tmp_path,
        ('<child link="forearm"/>', '<child link="wrist"/>'),
        ('<parent link="forearm"/>', '<parent link="wrist"/>'),
        ('<link name="forearm">', '<link name="wrist">'),
    )


def test_a_frame_name_shared_by_a_link_and_a_joint_means_the_link(tmp_path, rng):
    # Before: pinocchio's "Several frames match the filter" escaped.
    path = _forearm_named_wrist(tmp_path)
    robot = Robot.from_urdf(path, "wrist")
    elbow = Robot.from_urdf(DATA / "spatial4.urdf", "forearm")
    q = rng.uniform(-1, 1, 4)
    np.testing.assert_array_equal(robot.position(q), elbow.position(q))
    locked = Robot.from_urdf(path, "wrist", locked_joints=["wrist"])
    assert locked.joint_names == ["yaw", "shoulder", "elbow"]
    np.testing.assert_array_equal(locked.position(q[:3]), elbow.position(np.r_[q[:3], 0]))


# --------------------------------------------------------------- links without mass
def test_a_joint_that_moves_no_mass_is_named_with_the_links_to_fix(tmp_path, capsys):
    # Before: "M must be positive definite" at analysis time, with no hint.
    hand = SPATIAL4[
        SPATIAL4.index('  <link name="hand">') : SPATIAL4.index('  <joint name="tool_joint"')
    ]
    path = _urdf(tmp_path, (hand, '  <link name="hand"/>\n'))
    pattern = r"joint\(s\) 'wrist' move no mass.*'hand', 'tool'.*add inertials or lock"
    with pytest.raises(RobotModelError, match=pattern):
        Robot.from_urdf(path, "tool")
    _one_line_cli_error(capsys, "analyze", "--urdf", str(path), "--frame", "tool", "--q", "0,0,0,0")
    assert Robot.from_urdf(path, "tool", locked_joints=["wrist"]).n == 3


# --------------------------------------------------------------- floating and planar roots
@pytest.mark.parametrize("kind", ["floating", "planar"])
def test_a_floating_or_planar_base_must_be_locked(tmp_path, rng, capsys, spatial4, kind):
    # Before: reported as "missing effort limits" on the arm joints, which have them.
    root = (
        f'<link name="world"/><joint name="base_joint" type="{kind}"><parent link="world"/>'
        '<child link="base"/></joint><link name="base"/>'
    )
    path = _urdf(tmp_path, ('<link name="base"/>', root))
    with pytest.raises(
        RobotModelError, match=f"'base_joint' is {kind}.*fixed-base.*--lock base_joint"
    ):
        Robot.from_urdf(path, "tool")
    _one_line_cli_error(capsys, "analyze", "--urdf", str(path), "--frame", "tool", "--q", "0,0,0,0")
    robot = Robot.from_urdf(path, "tool", locked_joints=["base_joint"])
    for q, qd in _states(rng, 4, 2):
        for ours, ref in zip(_terms(robot, q, qd), _terms(spatial4, q, qd)):
            np.testing.assert_allclose(ours, ref, rtol=1e-13, atol=1e-13)
    assert (
        main(
            [
                "analyze",
                "--urdf",
                str(path),
                "--frame",
                "tool",
                "--lock",
                "base_joint",
                "--q",
                "0,0,0,0",
            ]
        )
        == 0
    )
    capsys.readouterr()


# --------------------------------------------------------------- other refusals
@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("<robot name='empty'></robot>", "has no <link>"),
        ("<robots><link name='a'/></robots>", "not <robot>"),
        ("<robot name='x'><link name='a'>", "cannot parse URDF"),
        (
            "<robot name='x'><link name='a'/><joint name='j' type='ball'/></robot>",
            "unknown joint type",
        ),
    ],
)
def test_files_that_are_not_urdf_arms(tmp_path, text, match):
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    with pytest.raises(RobotModelError, match=match):
        Robot.from_urdf(path, "a")


def test_a_byte_order_mark_is_not_part_of_the_document(tmp_path, spatial4):
    path = tmp_path / "bom.urdf"
    path.write_bytes(b"\xef\xbb\xbf" + SPATIAL4.replace('<?xml version="1.0"?>\n', "").encode())
    assert Robot.from_urdf(path, "tool").n == spatial4.n


@pytest.mark.parametrize(
    ("locked", "match"),
    [
        ("wrist", "sequence of joint names"),
        (["tool_joint"], "'tool_joint': it is a fixed joint"),
        (["knee"], "'knee': it is not a joint"),
    ],
)
def test_bad_joints_to_lock(locked, match):
    with pytest.raises(RobotModelError, match=match):
        Robot.from_urdf(DATA / "spatial4.urdf", "tool", locked_joints=locked)


def test_cli_lock_and_its_misuse(capsys):
    urdf = str(DATA / "spatial4.urdf")
    assert (
        main(["analyze", "--urdf", urdf, "--frame", "tool", "--lock", "wrist", "--q", "0,0.3,0.2"])
        == 0
    )
    out = capsys.readouterr().out
    assert "robot: spatial4" in out and "[   0.0000     0.3000     0.2000]" in out
    _one_line_cli_error(capsys, "analyze", "--robot", "panda", "--lock", "panda_joint1", "--q", "0")
    _one_line_cli_error(
        capsys, "analyze", "--urdf", urdf, "--frame", "tool", "--lock", "wrist,,", "--q", "0"
    )


def test_the_loaded_arm_analyses(tmp_path, rng):
    robot = Robot.from_urdf(_urdf(tmp_path, CONTINUOUS, MIMIC), "tool")
    result = analyze(robot, rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3))
    assert np.isfinite(result.radius)


def test_a_mimic_joint_pinocchio_cannot_order_must_be_locked():
    # pinocchio models a mimic joint only after its leader; such a file loads once it is locked
    path = DATA / "mimic_before_leader.urdf"
    with pytest.raises(RobotModelError, match="cannot model the mimic joint.*'a_joint'.*lock them"):
        Robot.from_urdf(path, "c_link")
    assert Robot.from_urdf(path, "c_link", locked_joints=["a_joint"]).joint_names == [
        "b_joint",
        "c_joint",
    ]
    # locking the leader locks the mimic joint with it
    assert Robot.from_urdf(path, "c_link", locked_joints=["b_joint"]).joint_names == ["c_joint"]
