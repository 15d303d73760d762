"""The explorer without a browser: control values -> analysis -> what the page draws.

Every number and primitive of a Frame is checked against ``dynmanip.analyze``
at the same state; the URDF mesh lookup is checked to stay inside the URDF's
package; the command line's refusals are one line with status 2.
"""

from __future__ import annotations

import logging
import math
import time
from pathlib import Path

import numpy as np
import pytest

import dynmanip as dm
from _viser import CAMERA_MESSAGE
from dynmanip.cli import main
from dynmanip.explore import (
    DECIMALS,
    Explorer,
    Placement,
    ball_mesh,
    ellipsoid_mesh,
    nice_scale,
    polytope_edges,
    polytope_mesh,
    presets_for,
    read_trajectory,
    read_visuals,
    resolve_mesh,
)
from dynmanip.explore._presets import FIGURE3_MOVING_BEST, FIGURE3_STATIC_BEST
from dynmanip.studies.paper import CASE_A_Q

Q1 = np.array(CASE_A_Q)
QD1 = np.ones(3)


def _polygon_area(P) -> float:
    x, y = P[:, 0], P[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


@pytest.fixture(scope="module")
def arm():
    return Explorer(dm.chiacchio3())


@pytest.fixture(scope="module")
def panda():
    try:
        return Explorer(dm.load_robot("panda"))
    except dm.RobotModelError as exc:  # without the [robots] extra
        pytest.skip(str(exc))


def test_frame_readouts_are_those_of_analyze(arm):
    f = arm.frame(Q1, QD1, direction=[-1, 0], scale=0.02)
    a = dm.analyze(dm.chiacchio3(), Q1, QD1, direction=[-1, 0])
    r = f.readouts
    assert r.radius == a.radius and r.margin == a.margin
    assert r.x_vel_norm == pytest.approx(np.linalg.norm(a.x_vel), abs=0)
    assert r.x_grav_norm == pytest.approx(np.linalg.norm(a.x_grav), abs=0)
    assert r.directional == a.directional.max
    text = r.text()
    assert text["radius"] == f"{a.radius:.{DECIMALS}f}" == "21.865"
    assert text["x_grav_norm"] == "12.392"
    assert text["ratio"] == "0.31" and not r.velocity_dominates
    html = r.html(0.02)
    assert '<td id="dm-radius"' in html and ">21.865<" in html
    assert 'data-velocity-dominates="false"' in html and "0.02 m per m/s²" in html


def test_ratio_is_highlighted_when_velocity_dominates(arm):
    r = arm.frame(Q1, 4 * QD1).readouts  # x_vel grows with |qd|^2: 16 x 3.85 > 12.39
    assert r.velocity_dominates and r.ratio > 1
    assert 'data-velocity-dominates="true"' in r.html(0.01) and "velocity dominates" in r.html(0.01)
    still = arm.frame(Q1, np.zeros(3)).readouts
    assert still.x_vel_norm == 0 and still.text()["ratio"] == "0.00"


def test_planar_drawing_is_the_polytope_at_the_end_effector(arm):
    scale = 0.02
    f = arm.frame(Q1, QD1, scale=scale)
    a = f.analysis
    x = np.append(a.terms.x, 0.0)
    assert np.allclose(f.arm[-1], x)
    # the polygon: its vertices at x + scale * V in the plane, its fan covering its area
    V = a.polytope.vertices
    assert np.allclose(f.polytope.vertices[:, :2], a.terms.x + scale * V)
    assert np.all(f.polytope.vertices[:, 2] < 0)  # under the arm, seen head-on from +z
    assert f.polytope.area() == pytest.approx(scale**2 * _polygon_area(V), rel=1e-12)
    assert f.polytope_edges.shape == (len(V), 2, 3)
    # the arrows: x_grav from the end-effector, x_vel from its tip
    xg, xv = scale * a.x_grav, scale * a.x_vel
    assert np.allclose(f.arrows[0, :, :2], [a.terms.x, a.terms.x + xg])
    assert np.allclose(f.arrows[1, :, :2], [a.terms.x + xg, a.terms.x + xg + xv])
    # the ball of radius r* around zero acceleration (the end-effector)
    d = np.linalg.norm(f.ball.vertices[:, :2] - a.terms.x, axis=1)
    assert np.allclose(d, scale * a.radius)
    # the ellipsoids' boundaries: on the ellipse, centred where analyze puts them
    for mesh, e in (
        (f.ellipsoid, a.ellipsoid),
        (f.ellipsoid_gravity_only, a.ellipsoid_gravity_only),
    ):
        u = (mesh.vertices[:, :2] - a.terms.x) / scale - e.center
        coords = u @ e.axes.T / e.radii
        assert np.allclose(np.linalg.norm(coords, axis=1), 1.0)
    assert not np.allclose(a.ellipsoid.center, a.ellipsoid_gravity_only.center)


def test_direction_line_ends_at_the_best_acceleration(arm):
    f = arm.frame(Q1, QD1, direction=[-1, 0], scale=0.01)
    t = f.analysis.directional.max
    assert np.allclose(
        f.direction_line[0, 1, :2], f.analysis.terms.x + 0.01 * t * np.array([-1, 0])
    )


def test_spatial_polytope_mesh_is_closed_and_exact(panda):
    q, qd = presets_for(panda.robot)[1].q, presets_for(panda.robot)[1].qd
    scale = 0.005
    f = panda.frame(q, qd, scale=scale)
    P = f.analysis.polytope
    assert P.rank == 3
    assert np.allclose(f.polytope.vertices, f.analysis.terms.x + scale * P.vertices)
    # closed surface: every triangle edge is shared by exactly two triangles
    edges = {}
    for tri in f.polytope.faces:
        for i, j in zip(tri, np.roll(tri, -1)):
            key = (min(i, j), max(i, j))
            edges[key] = edges.get(key, 0) + 1
    assert set(edges.values()) == {2}
    # its volume (divergence theorem over the outward triangles) is the zonotope's:
    # |det| summed over all 3-subsets of generators, times 8
    V = (f.polytope.vertices - f.analysis.terms.x) / scale
    a, b, c = (V[f.polytope.faces[:, k]] for k in range(3))
    volume = np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0
    G = P.generators
    k = G.shape[1]
    exact = sum(
        abs(np.linalg.det(G[:, [i, j, m]]))
        for i in range(k)
        for j in range(i + 1, k)
        for m in range(j + 1, k)
    )
    assert volume == pytest.approx(8 * exact, rel=1e-9)
    assert len(f.polytope_edges) == len(P.vertices) + len(P.faces) - 2  # Euler
    e = f.analysis.ellipsoid
    u = (f.ellipsoid.vertices - f.analysis.terms.x) / scale - e.center
    assert np.allclose(np.linalg.norm(u @ e.axes.T / e.radii, axis=1), 1.0)
    assert np.allclose(
        np.linalg.norm(f.ball.vertices - f.arm[-1], axis=1), scale * f.analysis.radius
    )


def test_flat_polytope_is_drawn_as_its_segment(arm):
    f = arm.frame([0.0, 0.0, 0.0], [0.0, 0.0, 0.0])  # stretched out: J M^-1 L has rank 1
    assert f.analysis.polytope.rank == 1
    assert f.polytope.empty and f.ball.empty and f.polytope_edges.shape == (1, 2, 3)


def test_meshes_of_degenerate_sets_are_empty():
    place = Placement.for_axes([0, 0, 0], 1.0, (0, 1))
    point = dm.Ellipsoid(center=np.zeros(2), axes=np.eye(2), radii=np.zeros(2))
    assert ellipsoid_mesh(point, place).empty
    assert ball_mesh(0.0, 2, place).empty and not ball_mesh(1.0, 2, place).empty
    Z = dm.zonotope(np.zeros((2, 3)), np.zeros(2))
    assert polytope_mesh(Z, place).empty and polytope_edges(Z, place).shape == (0, 2, 3)


def test_payload_and_gravity_rebuild_the_arm():
    ex = Explorer(dm.chiacchio3())
    ex.set_model(payload=6.5, gravity=9.0)
    a = dm.analyze(dm.chiacchio3(payload=6.5, gravity=9.0), Q1, QD1)
    assert ex.frame(Q1, QD1).readouts.radius == pytest.approx(a.radius, rel=1e-12)
    ex.set_model(payload=0.0, gravity=9.81)
    assert ex.frame(Q1, QD1).readouts.radius == dm.analyze(dm.chiacchio3(), Q1, QD1).radius
    for bad in (-1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="payload"):
            ex.set_model(payload=bad)
        with pytest.raises(ValueError, match="gravity"):
            ex.set_model(gravity=bad)


def test_bad_controls_are_refused_with_a_message(arm):
    with pytest.raises(ValueError, match="qd"):
        arm.frame(Q1, [math.nan, 0, 0])
    with pytest.raises(ValueError, match="scale"):
        arm.frame(Q1, QD1, scale=0.0)
    with pytest.raises(ValueError, match="two or three linear task components"):
        Explorer(_one_axis_robot())
    with pytest.raises(ValueError, match="has x,y,rz"):  # angular: not a point in space
        Explorer(dm.chiacchio3(axes="x,y,rz"))


def _one_axis_robot():
    path = Path(__file__).parent / "data" / "spatial4.urdf"
    return dm.Robot.from_urdf(path, "tool", axes="z")


def test_presets_are_the_papers_states(arm):
    presets = arm.presets
    assert np.allclose(presets[0].q, CASE_A_Q) and np.allclose(presets[0].qd, 1.0)
    assert [p.name[:9] for p in presets[1:5]] == [
        "Figure 3a",
        "Figure 3b",
        "Figure 3c",
        "Figure 3d",
    ]
    # the Figure 3 postures are case B's optima (the static one gives 67.3 m/s^2 leftward)
    from dynmanip.studies import case_b

    s = case_b.compute()["search"]
    for (q, qd), best in (
        (FIGURE3_STATIC_BEST, s.static_best),
        (FIGURE3_MOVING_BEST, s.moving_best),
    ):
        assert np.allclose(q, best.q, atol=1e-9) and np.allclose(qd, best.qd, atol=1e-9)
    left = dm.analyze(dm.chiacchio3(), FIGURE3_STATIC_BEST[0], direction=[-1, 0])
    assert round(left.directional.max, 1) == 67.3


def test_named_arm_presets_lie_within_the_joint_limits(panda):
    r = panda.q_ranges()
    for p in panda.presets:
        assert np.all(np.asarray(p.q) >= r[:, 0]) and np.all(np.asarray(p.q) <= r[:, 1])
    assert panda.speed_for([0, 0, 5.0]) == 8.0 and panda.speed_for([0.5]) == 2.0


def test_slider_positions_wrap_unlimited_joints(arm):
    assert np.allclose(
        arm.slider_q([3 * np.pi / 2, 0.1, -7.0]), [-np.pi / 2, 0.1, -7.0 + 2 * np.pi]
    )


def test_nice_scale():
    assert [nice_scale(v) for v in (0.026, 0.0119, 0.5, 7.0, 1.0)] == [0.02, 0.01, 0.5, 5.0, 1.0]


def test_trajectory_samples_and_case_c_table(tmp_path):
    path = tmp_path / "lift.csv"
    t = np.linspace(0.0, 1.0, 11)
    q = np.column_stack([t, -t, 2 * t])
    dm.states.States.from_arrays(q, np.ones_like(q), t).write_csv(path, {"tau1": t, "phase": t})
    states = read_trajectory(path, 3)  # extra columns, as in case C's trajectory.csv
    assert np.allclose(states.q, q) and np.allclose(states.qd, 1.0)
    ex = Explorer(dm.chiacchio3(), trajectory=states)
    i = ex.index_at(0.42)
    assert i == 5 and np.allclose(ex.state_at(i)[0], q[5])
    with pytest.raises(ValueError, match="joints"):
        Explorer(dm.chiacchio3(), trajectory=dm.states.States.from_arrays(np.zeros((2, 2))))
    bad = tmp_path / "bad.csv"
    bad.write_text("t,q1,q2,q3,phase\n0,0,0,0,1\n1,0,x,0,1\n")
    with pytest.raises(ValueError, match=r"line 3 \(data row 2\), column q2"):
        read_trajectory(bad, 3)


# ------------------------------------------------------------------ URDF meshes
def test_meshes_are_read_only_from_inside_the_urdf_package(tmp_path):
    pkg = tmp_path / "my_arm"
    (pkg / "urdf").mkdir(parents=True)
    (pkg / "meshes").mkdir()
    (pkg / "meshes" / "link.stl").write_text("solid x\nendsolid x\n")
    (pkg / "meshes" / "notes.txt").write_text("not a mesh")
    outside = tmp_path / "secret.stl"
    outside.write_text("solid s\nendsolid s\n")
    (pkg / "meshes" / "sneaky.stl").symlink_to(outside)
    urdf = pkg / "urdf" / "arm.urdf"
    urdf.write_text("<robot name='a'/>")
    inside = (pkg / "meshes" / "link.stl").resolve()
    assert resolve_mesh("package://my_arm/meshes/link.stl", urdf) == inside
    assert resolve_mesh("../meshes/link.stl", urdf) == inside
    assert resolve_mesh(f"file://{inside}", urdf) == inside
    for name in (
        "package://my_arm/../secret.stl",
        "../../secret.stl",
        f"file://{outside}",
        "file:///etc/passwd",
        "package://other_pkg/meshes/link.stl",
        "package://my_arm/meshes/sneaky.stl",  # a link out of the package
        "../meshes/notes.txt",  # not a mesh
        "../meshes/missing.stl",
    ):
        assert resolve_mesh(name, urdf) is None, name


def test_panda_visuals_are_its_package_meshes(panda):
    robot = panda.robot
    frames = {f.name for f in robot.pinocchio_model.frames}
    visuals = read_visuals(robot.urdf_path, frames)
    links = {v.link for v in visuals}
    assert {"panda_link0", "panda_link7", "panda_hand"} <= links
    assert all(v.path.suffix == ".dae" for v in visuals)
    root = Path(dm.robot.example_robot_data_dir()).resolve().parent
    assert all(v.path.is_relative_to(root) for v in visuals)
    ex = Explorer(
        robot, visual_links=[v.link for v in visuals], visual_origins=[v.origin for v in visuals]
    )
    f = ex.frame(ex.presets[0].q)
    hand = [k for k, v in enumerate(visuals) if v.link == "panda_hand"][0]
    expected = robot.frame_placements(ex.presets[0].q, ["panda_hand"])[0] @ visuals[hand].origin
    assert np.allclose(f.link_poses[hand], expected)


def test_simplified_mesh_keeps_shape_and_colours():
    trimesh = pytest.importorskip("trimesh")
    from dynmanip.explore._simplify import simplify_mesh

    sphere = trimesh.creation.icosphere(subdivisions=5, radius=0.1)  # 20 480 triangles
    sphere.visual.vertex_colors = np.where(sphere.vertices[:, 2:] > 0, [200, 0, 0, 255], 255)
    thin = simplify_mesh(sphere, 1500)
    assert 200 < len(thin.faces) <= 1500
    assert np.allclose(thin.bounds, sphere.bounds, atol=0.01)  # within about one cell
    radii = np.linalg.norm(thin.vertices, axis=1)
    assert radii.max() <= 0.1 + 1e-12 and radii.min() > 0.09  # cell means lie just inside
    assert thin.area == pytest.approx(sphere.area, rel=0.05)
    assert thin.faces.max() < len(thin.vertices) and len(np.unique(thin.faces)) == len(radii)
    top = thin.visual.vertex_colors[thin.vertices[:, 2] > 0.05]
    assert (top[:, :3] == [200, 0, 0]).all()  # colours follow their vertices
    assert simplify_mesh(thin, 1500) is thin  # small enough already: unchanged
    with pytest.raises(ValueError, match="max_faces"):
        simplify_mesh(sphere, 0)


def test_panda_meshes_are_thinned_for_the_browser(panda):
    from dynmanip.explore import load_meshes
    from dynmanip.explore._simplify import MAX_FACES

    robot = panda.robot
    visuals = read_visuals(robot.urdf_path, {f.name for f in robot.pinocchio_model.frames})
    full = load_meshes(visuals, max_faces=None)
    thin = load_meshes(visuals)
    assert sum(len(m.faces) for _, m in full) > 100_000
    assert all(len(m.faces) <= MAX_FACES for _, m in thin)
    for (_, a), (_, b) in zip(full, thin):
        assert np.allclose(a.bounds, b.bounds, atol=0.005)  # 5 mm on links 10-30 cm long


# -------------------------------------------------------------------- command line
def _one_line_error(capsys, argv) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    return err


def test_cli_without_viser_says_how_to_install(monkeypatch, capsys):
    import dynmanip.cli.explore as cli_explore

    monkeypatch.setattr(cli_explore.importlib.util, "find_spec", lambda name: None)
    err = _one_line_error(capsys, ["explore", "--no-browser"])
    assert "pip install 'dynmanip[explore]'" in err


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--port", "70000"], "--port"),
        (["--host", "no-such-host.invalid"], "--host"),
        (["--q", "1,2"], "--q must have 3 entries"),
        (["--robot", "nope"], "unknown robot"),
        (["--trajectory", "missing.csv"], "missing.csv"),
    ],
)
def test_cli_refuses_bad_input_in_one_line(capsys, argv, words):
    pytest.importorskip("viser")
    err = _one_line_error(capsys, ["explore", "--no-browser", "--port", "0", *argv])
    assert words in err


def test_bad_values_from_a_client_are_logged_and_ignored(caplog):
    """What a malformed GUI message can put into a control: the page keeps its last frame."""
    pytest.importorskip("viser")
    from dynmanip.explore import ExplorerApp

    app = ExplorerApp(Explorer(dm.chiacchio3()), host="127.0.0.1", port=0)
    try:
        deadline = time.monotonic() + 20
        while app.frames_drawn < 1 and time.monotonic() < deadline:
            time.sleep(0.02)
        good = app.last_frame.readouts.radius
        drawn = app.frames_drawn
        with caplog.at_level(logging.WARNING, logger="dynmanip.explore"):
            app._qd[0].value = math.nan
            app._gravity.value = -5.0
            time.sleep(0.5)
        assert app.frames_drawn == drawn and app.last_frame.readouts.radius == good
        assert "ignored the controls' values" in caplog.text
        app._qd[0].value = 1.0  # back to a state the analysis takes
        app._gravity.value = 9.81
        while app.frames_drawn == drawn and time.monotonic() < deadline:
            time.sleep(0.02)
        assert app.last_frame.readouts.radius == dm.analyze(dm.chiacchio3(), Q1, QD1).radius
        app._qd[1].value = 1e6  # outside the slider: clipped to the speed range
        time.sleep(0.5)
        assert np.allclose(app.last_frame.analysis.terms.qd, [1.0, 4.0, 1.0])
    finally:
        app.close()


def test_garbage_frames_keep_the_connection_and_are_logged(caplog):
    """Without a browser: garbage on a raw websocket, then a valid move on the same one."""
    pytest.importorskip("viser")
    import msgspec
    import viser
    from websockets.sync.client import connect

    from dynmanip.explore import ExplorerApp
    from dynmanip.explore._scene import grid_segments

    lines, axes = grid_segments(1.0, 0.25, -0.01)
    assert lines.shape == (
        2 * 8,
        2,
        3,
    )  # -1, -0.75, .., 1 but 0, along x and y and axes.shape == (2, 2, 3)
    assert np.all(lines[..., 2] == np.float32(-0.01)) and not np.any(np.all(lines == 0, axis=-1))
    app = ExplorerApp(Explorer(dm.chiacchio3()), host="127.0.0.1", port=0)
    uuid = app._qd[0]._impl.uuid
    try:
        with caplog.at_level(logging.WARNING, logger="dynmanip.explore"):
            url = f"ws://127.0.0.1:{app.port}"
            with connect(url, subprotocols=[f"viser-v{viser.__version__}"]) as ws:
                ws.send(msgspec.msgpack.encode(CAMERA_MESSAGE))
                for garbage in (
                    b"\x92\xc1",
                    "text",
                    msgspec.msgpack.encode({"type": "Nope"}),
                    msgspec.msgpack.encode(
                        {"type": "GuiUpdateMessage", "uuid": uuid, "updates": 1}
                    ),
                ):
                    ws.send(garbage)
                move = {"type": "GuiUpdateMessage", "uuid": uuid, "updates": {"value": 3.0}}
                ws.send(msgspec.msgpack.encode(move))
                deadline = time.monotonic() + 20
                while app._qd[0].value != 3.0 and time.monotonic() < deadline:
                    time.sleep(0.02)
                while time.monotonic() < deadline:
                    f = app.last_frame
                    if f is not None and f.analysis.terms.qd[0] == 3.0:
                        break
                    time.sleep(0.02)
        want = dm.analyze(dm.chiacchio3(), Q1, [3.0, 1.0, 1.0]).radius
        assert app.last_frame.readouts.radius == pytest.approx(want)
        assert caplog.text.count("ignored a malformed message") == 3, caplog.text
        assert caplog.text.count("could not be applied") == 1, caplog.text
    finally:
        app.close()
