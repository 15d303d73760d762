"""Task spaces beyond the frame position (issue 11): angular components, m = 1..6, task_scale.

The references are independent of the code under test: central differences of
the Jacobian for J_dot qd, the URDF twin of the paper's arm for the planar
angular row, and scipy's Qhull over every torque corner for the polytopes and
for r* under weights (the MuJoCo oracle checks the 6-D terms of every named arm
in ``test_mujoco_oracle.py``).
"""

from __future__ import annotations

import itertools
import json
import os

import numpy as np
import pytest

import dynmanip as dm
from _reference import assert_same_facets, corner_hull, lp_directional, lp_radius
from dynmanip.cli import main
from dynmanip.redundancy import self_motion
from dynmanip.robot import AXIS_NAMES, Robot, chiacchio3, load_robot, parse_axes, radius_units

DATA = os.path.join(os.path.dirname(__file__), "data")
SIX = "x,y,z,rx,ry,rz"
PANDA_Q = np.array([0.1, -0.4, 0.2, -2.1, 0.1, 1.9, 0.6])


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("xyz", (0, 1, 2)),
        ("xz", (0, 2)),
        ("x,y,z,rx,ry,rz", (0, 1, 2, 3, 4, 5)),
        ("rz", (5,)),
        ("x, RZ", (0, 5)),
        ("ry,x", (4, 0)),
        (("x", "rz"), (0, 5)),
        ((0, 2, 5), (0, 2, 5)),
    ],
)
def test_parse_axes_forms(text, expected):
    assert parse_axes(text) == expected
    assert [AXIS_NAMES[i] for i in expected] == [AXIS_NAMES[i] for i in parse_axes(text)]


@pytest.mark.parametrize(
    ("bad", "needle"),
    [
        ("", "use x, y, z, rx"),
        ("x,w", "unknown component 'w'"),
        ("rxry", "unknown component 'r'"),
        ("x,,y", "use x, y, z"),
        ("x,x", "must not repeat"),
        ((0, 6), "indices 0..5"),
        ((True,), "indices 0..5"),
        ((), "at least one"),
    ],
)
def test_parse_axes_refuses_with_a_reason(bad, needle):
    with pytest.raises(ValueError, match=needle):
        parse_axes(bad)


@pytest.fixture(scope="module")
def panda6():
    return load_robot("panda", axes=SIX)


def test_six_rows_extend_the_position_task(panda6):
    """The first three rows are the existing position task, unchanged."""
    panda3 = load_robot("panda")
    qd = np.linspace(-1.0, 1.0, 7)
    t6, t3 = (
        panda6.batch_terms(PANDA_Q[None], qd[None])[0],
        panda3.batch_terms(PANDA_Q[None], qd[None])[0],
    )
    np.testing.assert_array_equal(t6.J[:3], t3.J)
    np.testing.assert_array_equal(t6.jdot_qdot[:3], t3.jdot_qdot)
    np.testing.assert_array_equal(t6.x[:3], t3.x)
    np.testing.assert_array_equal(t6.M, t3.M)
    # the single-state methods take other pinocchio routes: equal to round-off
    np.testing.assert_allclose(panda6.jacobian(PANDA_Q), t6.J, rtol=0, atol=1e-14)
    np.testing.assert_allclose(panda6.jdot_qdot(PANDA_Q, qd), t6.jdot_qdot, rtol=0, atol=1e-14)
    np.testing.assert_allclose(panda6.position(PANDA_Q), t6.x, rtol=0, atol=1e-15)


def test_jdot_qdot_is_the_derivative_of_the_jacobian(panda6):
    """J_dot qd = d/dt (J(q(t))) qd along q(t) = q + t qd, by central differences, for the
    angular rows too (where the classical and spatial accelerations coincide)."""
    rng = np.random.default_rng(11)
    for _ in range(3):
        q = rng.uniform(-1.5, 1.5, 7)
        qd = rng.normal(size=7)
        h = 1e-6
        dJ = (panda6.jacobian(q + h * qd) - panda6.jacobian(q - h * qd)) / (2 * h)
        np.testing.assert_allclose(panda6.jdot_qdot(q, qd), dJ @ qd, rtol=1e-6, atol=1e-7)


def test_urdf_twin_of_the_paper_arm_has_the_same_angular_row():
    """The x-z URDF of the paper's arm turns about -y: its ry row is minus chiacchio3's rz."""
    twin = Robot.from_urdf(os.path.join(DATA, "chiacchio3_xz.urdf"), "tip", axes="x,z,ry")
    arm = chiacchio3(axes="x,y,rz")
    rng = np.random.default_rng(5)
    flip = np.diag([1.0, 1.0, -1.0])
    for _ in range(4):
        q, qd = rng.uniform(-3, 3, 3), rng.normal(size=3)
        a = dm.analyze(arm, q, qd)
        b = dm.analyze(twin, q, qd)
        np.testing.assert_allclose(b.terms.J, flip @ a.terms.J, atol=1e-12)
        np.testing.assert_allclose(b.terms.jdot_qdot, flip @ a.terms.jdot_qdot, atol=1e-12)
        np.testing.assert_allclose(b.x_vel, flip @ a.x_vel, atol=1e-11)
        np.testing.assert_allclose(b.x_grav, flip @ a.x_grav, atol=1e-11)


def test_mixed_task_without_weights_has_no_radius_but_everything_else():
    arm = chiacchio3(axes="x,y,rz")
    units = radius_units(arm)
    assert units.scale is None and "mixes m/s^2 and rad/s^2" in units.undefined
    a = dm.analyze(arm, [1.5708, -1.5708, -1.5708], [1, 1, 1], direction=[1, 0, 0])
    assert np.isnan(a.radius) and np.isnan(a.margin)
    assert a.radius_undefined == units.undefined
    assert a.polytope.normals.shape == (6, 3) and a.directional.max > 0
    assert np.all(a.ellipsoid.radii > 0)
    d = a.to_dict()
    assert d["radius"] is None and d["margin"] is None
    assert d["radius_undefined"] == units.undefined and d["task_axes"] == ["x", "y", "rz"]
    json.dumps(d, allow_nan=False)  # valid JSON: no NaN
    batch = dm.analyze_batch(arm, [[0.3, 0.2, 0.1]] * 3)
    assert np.isnan(batch.radius).all() and batch.radius_undefined == units.undefined
    # a purely angular task has one unit: r* is defined (rad/s^2)
    assert radius_units(load_robot("panda", axes="rx,ry,rz")).undefined is None


def _corners(a) -> np.ndarray:
    """Every image ``c + G s`` of a torque corner, s in {-1, 1}^n (the brute force)."""
    P = a.polytope
    signs = np.array(list(itertools.product((-1.0, 1.0), repeat=P.generators.shape[1])))
    return P.center + signs @ P.generators.T


def _hull_margin(points: np.ndarray) -> float:
    """Signed margin of the origin in the hull of ``points`` (inside: min facet distance)."""
    _, slack, _ = corner_hull(points, 1e-9 * float(np.abs(points).max()))
    assert np.all(slack > 0), "the reference expects the origin inside"
    return float(slack.min())


@pytest.mark.parametrize("scale", [(1.0, 1.0, 0.5), (2.0, 0.3, 0.05), (1.0, 1.0, 1.0)])
def test_radius_under_task_scale_is_the_weighted_hull_margin(scale):
    arm = chiacchio3(axes="x,y,rz", task_scale=scale)
    rng = np.random.default_rng(17)
    for _ in range(5):
        q, qd = rng.uniform(-3, 3, 3), 0.3 * rng.normal(size=3)
        a = dm.analyze(arm, q, qd)
        P, w = a.polytope, np.array(scale)
        want = lp_radius(w[:, None] * P.generators, w * P.center)  # the weighted polytope
        if want == 0.0:
            assert a.margin <= 0  # outside: the margin is minus a distance
            continue
        assert a.radius == pytest.approx(want, rel=1e-9)
        np.testing.assert_array_equal(a.task_scale, scale)
        batch = dm.analyze_batch(arm, q[None], qd[None])
        assert batch.radius[0] == pytest.approx(a.radius, rel=1e-12)


def test_task_scale_is_validated_and_carried():
    with pytest.raises(ValueError, match="task_scale must have 2"):
        chiacchio3(task_scale=[1.0])
    with pytest.raises(ValueError, match="positive"):
        chiacchio3(task_scale=[1.0, -1.0])
    arm = chiacchio3(axes="x,y,rz").with_task_scale([1, 1, 0.1])
    assert arm.task_scale.tolist() == [1.0, 1.0, 0.1] and arm.task_axes == ("x", "y", "rz")
    assert arm.with_payload(1.0).task_scale.tolist() == [1.0, 1.0, 0.1]
    with pytest.raises(ValueError):
        arm.task_scale[0] = 2.0  # read-only


@pytest.mark.parametrize(
    "command",
    [
        ["sweep", "--samples", "10", "--out", "{tmp}"],
        ["velocity", "--q", "1.5708,-1.5708,-1.5708", "--out", "{tmp}"],
    ],
)
def test_commands_built_on_r_star_refuse_a_mixed_task_in_one_line(command, capsys, tmp_path):
    args = [c.replace("{tmp}", str(tmp_path / "out")) for c in command]
    code = main([*args, "--axes", "x,y,rz"])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "--task-scale" in err, err


def test_cli_analyze_mixed_task(capsys):
    q = ["--q", "1.5708,-1.5708,-1.5708", "--qd", "1,1,1"]
    assert main(["analyze", *q, "--axes", "x,y,rz"]) == 0
    out = capsys.readouterr().out
    assert "task: x, y (m/s^2); rz (rad/s^2)" in out
    assert "acceleration radius r* undefined: r* is undefined on the task x,y,rz" in out
    assert main(["analyze", *q, "--axes", "x,y,rz", "--task-scale", "1,1,0.5", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["task_scale"] == [1.0, 1.0, 0.5] and data["radius"] > 0
    assert "radius_undefined" not in data


def test_cli_posture_refuses_angular_components(capsys):
    q = ",".join(map(str, PANDA_Q))
    args = ["posture", "--robot", "panda", "--axes", SIX, "--q", q, "--direction", "1,0,0,0,0,0"]
    assert main(args) == 2
    out, err = capsys.readouterr()
    assert out == "" and len(err.strip().splitlines()) == 1 and "angular components" in err


def test_self_motion_refuses_angular_components():
    arm = load_robot("panda", axes="x,y,z,rz")
    with pytest.raises(ValueError, match="angular components"):
        self_motion(arm, PANDA_Q)


def test_analyses_built_on_r_star_refuse_a_mixed_task():
    from dynmanip.redundancy import posture_search
    from dynmanip.sweep import sweep
    from dynmanip.velocity_map import robustness_along, velocity_analysis

    arm = chiacchio3(axes="x,y,rz")
    q = [1.5708, -1.5708, -1.5708]
    calls = {
        "sweep": lambda: sweep(arm, samples=4),
        "velocity_sweep": lambda: dm.velocity_sweep(arm, q, [1, 1, 1], [0, 1]),
        "velocity_analysis": lambda: velocity_analysis(arm, q),
        "robustness_along": lambda: robustness_along(arm, [q], [[1, 1, 1]]),
        "posture_search": lambda: posture_search(arm, [q], [1, 0, 0]),
    }
    for name, call in calls.items():
        with pytest.raises(ValueError, match=f"{name} needs r\\*.*--task-scale"):
            call()
    # with weights each of them runs
    weighted = arm.with_task_scale([1.0, 1.0, 0.5])
    summary = sweep(weighted, samples=4).to_dict()
    assert summary["states"] == 4 and summary["task_axes"] == ["x", "y", "rz"]
    assert summary["task_scale"] == [1.0, 1.0, 0.5]
    assert dm.velocity_sweep(weighted, q, [1, 1, 1], [0, 1]).radius[0] > 0


# ----------------------------------------------------------------------- m = 1 .. 6 on real arms
TASKS = ["z", "x,rz", "x,y,z", "x,y,z,rz", "x,y,z,rx,rz", SIX]


@pytest.mark.parametrize("task", TASKS)
def test_panda_polytope_in_every_task_dimension_is_the_corner_hull(task):
    """m = 1..6 on the Panda: facets equal Qhull over the 2^7 torque corners, r* the hull
    margin, the directional capability an LP, and the batch equals the single state."""
    robot = load_robot("panda", axes=task, task_scale=None)
    m = robot.m
    rng = np.random.default_rng(31 + m)
    weights = np.where([name.startswith("r") for name in robot.task_axes], 0.1, 1.0)
    weighted = robot.with_task_scale(weights)
    for _ in range(2):
        q, qd = rng.uniform(robot.q_min, robot.q_max), rng.normal(size=7)
        u = rng.normal(size=m)
        u /= np.linalg.norm(u)
        a = dm.analyze(weighted, q, qd, direction=u)
        P = a.polytope
        assert P.rank == m
        corners = _corners(a)
        scale = float(np.abs(corners).max())
        if m == 1:
            np.testing.assert_allclose(np.sort(P.offsets), np.sort([corners.max(), -corners.min()]))
        else:
            N, d, _ = corner_hull(corners, 1e-8 * scale)
            assert_same_facets(P.normals, P.offsets, N, d, 1e-8 * scale, normal_tol=1e-8)
            assert np.all(P.normals @ corners.T <= P.offsets[:, None] + 1e-9 * scale)
        w_corners = corners * weights
        inside = np.all(w_corners.max(axis=0) > 0) and np.all(w_corners.min(axis=0) < 0)
        if m > 1 and inside and np.all(corner_hull(w_corners, 1e-9 * scale)[1] > 0):
            assert a.radius == pytest.approx(_hull_margin(w_corners), rel=1e-9)
        want = lp_directional(P.generators, P.center, u)
        got = a.directional.max
        assert (want is None and got is None) or got == pytest.approx(want, rel=1e-9, abs=1e-9)
        b = dm.analyze_batch(weighted, q[None], qd[None], direction=u)
        assert b.margin[0] == pytest.approx(a.margin, rel=1e-12, abs=1e-12 * scale)
        assert b.facet_count[0] == len(P.offsets)


def test_six_d_polytope_of_the_planar_twin_is_flat_and_exact():
    """The paper's arm in 6-D moves in three of them: a flat polytope (rank 3) whose
    support function is the corners' in every direction."""
    twin = Robot.from_urdf(os.path.join(DATA, "chiacchio3_xz.urdf"), "tip", axes=SIX)
    rng = np.random.default_rng(3)
    q, qd = rng.uniform(-3, 3, 3), rng.normal(size=3)
    a = dm.analyze(twin.with_task_scale([1, 1, 1, 0.5, 0.5, 0.5]), q, qd)
    P = a.polytope
    assert P.rank == 3 and a.radius == 0.0 and a.margin <= 0.0
    corners = _corners(a)
    for d in rng.normal(size=(50, 6)):
        support = np.max(corners @ d)
        assert np.all(P.normals @ corners.T <= P.offsets[:, None] + 1e-9)
        assert support <= np.max(P.vertices @ d) + 1e-9 * np.abs(corners).max()


def test_cli_states_the_unit_of_r_star(capsys, tmp_path):
    """rad/s^2 on an angular task, weighted units under --task-scale, m/s^2 by default."""
    base = ["sweep", "--samples", "20", "--quiet"]
    for k, (extra, unit) in enumerate(
        [
            (["--robot", "panda", "--axes", "rx,ry,rz"], "rad/s^2"),
            (["--axes", "x,y,rz", "--task-scale", "1,1,0.5"], "(weighted units)"),
            ([], "m/s^2"),
        ]
    ):
        assert main([*base, *extra, "--out", str(tmp_path / f"sweep{k}")]) == 0
        out = capsys.readouterr().out
        assert "global acceleration radius (min r*): moving" in out and f" {unit}," in out


@pytest.mark.parametrize("task", ["z", "x,z", "x,ry", "x,z,ry", "x,y,z,ry", SIX])
def test_urdf_twin_polytope_in_every_task_dimension_is_the_corner_hull(task):
    """The paper's arm from its URDF twin, m = 1..6: the facets against Qhull over its 2^3
    torque corners in the plane the arm moves in (x, z, ry), the directional capability
    against the LP.  Components the arm cannot move (y, rx, rz) make the polytope flat."""
    twin = Robot.from_urdf(os.path.join(DATA, "chiacchio3_xz.urdf"), "tip", axes=task)
    moving = [j for j, name in enumerate(twin.task_axes) if name in ("x", "z", "ry")]
    rng = np.random.default_rng(41 + twin.m)
    for _ in range(3):
        q, qd = rng.uniform(-3, 3, 3), rng.normal(size=3)
        u = rng.normal(size=twin.m)
        u[[j for j in range(twin.m) if j not in moving]] = 0.0
        u /= np.linalg.norm(u)
        a = dm.analyze(twin, q, qd, direction=u)
        P = a.polytope
        corners = _corners(a)
        scale = float(np.abs(corners).max())
        assert P.rank == len(moving)
        assert np.all(P.normals @ corners.T <= P.offsets[:, None] + 1e-9 * scale)
        if len(moving) >= 2:  # the facets within the plane of motion, against Qhull there
            plane = P.normals[:, moving]
            inner = np.linalg.norm(plane, axis=1) > 1 - 1e-12
            N, d, _ = corner_hull(corners[:, moving], 1e-8 * scale)
            assert_same_facets(plane[inner], P.offsets[inner], N, d, 1e-8 * scale, normal_tol=1e-8)
        want = lp_directional(P.generators, P.center, u)
        got = a.directional.max
        assert (want is None and got is None) or got == pytest.approx(want, rel=1e-9, abs=1e-9)
