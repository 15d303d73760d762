"""Case study C: the shipped policy lifts the payload, and the study's outputs hold up.

The study runs once per module (about ten seconds: simulation, a polytope
per 1 ms step, figures, GIF).  Containment of the attained accelerations is
re-checked with the independent sympy dynamics and an LP, not with the
library's own polytope code.
"""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from _reference import PlanarChainLagrangian, zonotope_contains
from dynmanip.lift import lift_success
from dynmanip.robot import CHIACCHIO3_LENGTHS, CHIACCHIO3_MASSES
from dynmanip.simulation import energy_scale
from dynmanip.studies import case_c


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    return case_c.run(tmp_path_factory.mktemp("case-c"))


@pytest.fixture(scope="module")
def rows(result):
    with (result.out_dir / "trajectory.csv").open() as fh:
        reader = csv.reader(fh)
        header = next(reader)
        data = np.array([[float(v) for v in row] for row in reader])
    return header, data


@pytest.fixture(scope="module")
def study():
    return case_c.simulate_lift()


def test_shipped_policy_meets_the_success_criterion(study):
    assert study.task.angle_tol == pytest.approx(math.radians(3.0))  # the paper-strict 3 deg
    assert study.task.speed_tol == pytest.approx(0.2) and study.task.hold == 1.0
    rep = lift_success(study.trajectory, study.task)
    assert rep.success
    assert rep.max_angle_error <= study.task.angle_tol
    assert rep.max_speed <= study.task.speed_tol
    # Straight up at the end (mod 2 pi), at rest, with the potential range gained.
    tr = study.trajectory
    err = (tr.q[-1] - study.task.q_goal + math.pi) % (2 * math.pi) - math.pi
    assert np.abs(err).max() < math.radians(5)
    gained = (tr.potential[-1] - tr.potential[0]) / energy_scale(study.robot)
    assert gained == pytest.approx(1.0, abs=0.01)


def test_shipped_policy_metadata_matches_its_simulation(study):
    meta = study.policy.metadata
    assert meta["payload_kg"] == 6.5
    assert meta["learning"]["command"].startswith("dynmanip lift --payload 6.5 --seed ")
    assert meta["learning"]["seed"] == 3 and meta["learning"]["budget"] == 4000
    assert meta["success"] is lift_success(study.trajectory, study.task).success
    assert meta["cost"] == pytest.approx(study.cost, rel=1e-9)


def test_outputs_written(result):
    names = {p.name for p in result.files}
    for name in (
        "figure5.png",
        "figure5.svg",
        "figure6.png",
        "figure6.svg",
        "lift.gif",
        "trajectory.csv",
        "summary.json",
    ):
        assert name in names
        assert (result.out_dir / name).stat().st_size > 0
    assert result.report.startswith("## Case study C")


def test_gif_is_small(result):
    from PIL import Image

    with Image.open(result.out_dir / "lift.gif") as im:
        assert 20 <= im.n_frames <= 80


def test_csv_columns_come_first_in_order(rows):
    header, data = rows
    assert tuple(header[: len(case_c.CSV_COLUMNS)]) == case_c.CSV_COLUMNS
    assert data.shape[0] == 5001 and np.all(np.isfinite(data))


def test_every_logged_torque_within_limits(rows):
    header, data = rows
    tau = data[:, [header.index(f"tau{j}") for j in (1, 2, 3)]]
    limits = np.array([100.0, 30.0, 4.0])
    assert np.all(np.abs(tau) <= limits)
    assert np.any(np.abs(tau) == limits)  # the limits are actually reached


def test_attained_accelerations_inside_polytopes(result, rows):
    assert result.summary["all_xdd_inside_polytope"]
    header, data = rows
    ref = PlanarChainLagrangian(CHIACCHIO3_LENGTHS, CHIACCHIO3_MASSES, payload=6.5)
    col = {name: header.index(name) for name in header}
    lo, hi = -np.array([100.0, 30.0, 4.0]), np.array([100.0, 30.0, 4.0])
    for k in range(0, data.shape[0], 97):
        q = data[k, [col["q1"], col["q2"], col["q3"]]]
        qd = data[k, [col["qd1"], col["qd2"], col["qd3"]]]
        xdd = data[k, [col["xdd_x"], col["xdd_y"]]]
        M, J = ref.mass_matrix(q), ref.jacobian(q)
        A = J @ np.linalg.inv(M)
        center = -A @ (ref.coriolis(q, qd) + ref.gravity(q)) + ref.jdot_qdot(q, qd)
        assert zonotope_contains(A, center, xdd, lo=lo, hi=hi), f"sample {k}"
        # The logged biases agree with the reference too.
        x_vel = -A @ ref.coriolis(q, qd) + ref.jdot_qdot(q, qd)
        np.testing.assert_allclose(
            data[k, [col["x_vel_x"], col["x_vel_y"]]], x_vel, rtol=1e-7, atol=1e-7
        )


def test_energy_balance_and_summary(result, study):
    s = result.summary
    assert isinstance(s["success"], bool)
    assert s["max_torque_excess"] <= 0.0
    study_scale = energy_scale(study.robot)
    assert s["max_energy_balance_error_J"] < 1e-6 * study_scale
    for key in ("final_state", "peak_x_vel", "nearest_singularity", "provenance"):
        assert key in s
    assert s["peak_x_vel"]["norm"] > 0 and 0 < s["peak_x_vel"]["t"] < 5
    sing = s["nearest_singularity"]
    # Not the trivially singular start (straight down) or end (straight up).
    assert 0.05 < sing["t"] < 4.0 and sing["sigma_min_J"] < 0.1
    data = json.loads((result.out_dir / "summary.json").read_text())
    assert data["success"] == s["success"]


def test_report_compares_every_feature(result):
    text = result.report
    for claim in ("limits early", "low-velocity posture", "downward", "kick", "kinetic into"):
        assert claim in text
    assert len(result.checks) >= 8


def test_registered():
    from dynmanip.studies import CASES

    assert CASES["case-c"] == "case_c"


def test_report_embeds_figures_5_and_6_and_the_gif(result):
    from _links import assert_links_resolve, assert_no_machine_paths

    text = (result.out_dir / "report.md").read_text()
    assert text == result.report
    for name in ("figure5.png", "figure6.png", "lift.gif"):
        assert f"]({name})" in text
    assert assert_links_resolve(result.out_dir / "report.md", result.out_dir) == 3
    assert_no_machine_paths(result.out_dir, result.out_dir)
    command = json.loads((result.out_dir / "summary.json").read_text())["provenance"]["command"]
    assert command.startswith("dynmanip lift") and " /" not in command


def test_figure5_is_readable_and_its_data_is_beside_it(result):
    """Two rows of four frames at a page width, not one 2,500 px strip; every point drawn
    (arm, polytope, attained acceleration, frame scale) in figure5.csv."""
    from PIL import Image

    with Image.open(result.out_dir / "figure5.png") as im:
        assert im.width <= 1700 and im.height > 0.8 * im.width
    with (result.out_dir / "figure5.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert {r["frame"] for r in rows} == {str(k) for k in range(1, 9)}
    assert {r["item"] for r in rows} == {
        "arm_point", "end_effector", "polytope_vertex", "x_bias", "xdd",
    }  # fmt: skip
    # Every frame's arrow ends inside its drawing: no "(shortened)" arrows any more.
    lim = float(sum(CHIACCHIO3_LENGTHS)) + 0.4
    for f in {r["frame"] for r in rows}:
        fr = [r for r in rows if r["frame"] == f]
        s = float(fr[0]["scale"])
        ee = next(
            np.array([float(r["x"]), float(r["y"])]) for r in fr if r["item"] == "end_effector"
        )
        drawn = [ee + s * np.array([float(r["x"]), float(r["y"])]) for r in fr
                 if r["item"] in ("polytope_vertex", "xdd")]  # fmt: skip
        assert np.abs(drawn).max() <= lim
