"""Direct policy search: cost and success criterion, a short seeded search, the lift CLI."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from dynmanip.cli import main
from dynmanip.lift import (
    PHASE2_LOG_GAINS,
    LiftTask,
    PolicyEncoding,
    SwitchingPDPolicy,
    initial_policy,
    lift_cost,
    lift_success,
    payload_curriculum,
    policy_search,
    rollout,
    wrap_angle,
)
from dynmanip.robot import chiacchio3
from dynmanip.simulation import simulate


@pytest.fixture(scope="module")
def task():
    return LiftTask(chiacchio3(payload=6.5))


@pytest.fixture(scope="module")
def short_task():
    # A 0.6 s episode keeps the search test to seconds; the cost is still the lift cost, and
    # without the hold-rate penalty (hold_rate=0) it is all the search minimizes.
    return LiftTask(chiacchio3(payload=6.5), duration=0.6, hold=0.2, hold_rate=0.0)


def _hold(task, q0, qd0=None, duration=None):
    """Simulate a stiff PD at upright from (q0, qd0)."""
    L = task.robot.tau_limits
    up = task.q_goal
    p = SwitchingPDPolicy(up, 25 * L, 3 * L, up, 25 * L, 3 * L, 0.0)
    return simulate(task.robot, p, q0, qd0, duration=duration or task.duration, dt=task.dt)


def test_success_when_resting_upright(task):
    traj = _hold(task, task.q_goal, duration=2.0)
    rep = lift_success(traj, task)
    assert rep.success and rep.time_upright == 0.0
    assert rep.max_angle_error < 1e-9 and rep.max_speed < 1e-9
    # Already up: the deficit is zero and so is the hold-window penalty.
    assert lift_cost(traj, task) == pytest.approx(0.0, abs=1e-9)


def test_success_is_modulo_two_pi(task):
    q0 = task.q_goal + np.array([-2 * math.pi, 2 * math.pi, 0.0])
    L = task.robot.tau_limits
    p = SwitchingPDPolicy(q0, 25 * L, 3 * L, q0, 25 * L, 3 * L, 0.0)
    traj = simulate(task.robot, p, q0, duration=1.5)
    assert lift_success(traj, task).success


def test_no_success_when_hanging(task):
    traj = simulate(task.robot, lambda t, q, qd: np.zeros(3), task.q_start, duration=1.5)
    rep = lift_success(traj, task)
    assert not rep.success and rep.time_upright is None
    assert rep.max_angle_error == pytest.approx(math.pi, abs=1e-6)
    assert lift_cost(traj, task) > 1.0  # full deficit plus a large hold penalty


def test_success_needs_small_speeds(task):
    # Upright but moving: a 0.5 rad/s spin of joint 3 violates the 0.2 rad/s bound.
    traj = _hold(task, task.q_goal, [0.0, 0.0, 0.5], duration=1.0)
    rep = lift_success(traj, task)
    assert rep.max_speed > 0.2 or not rep.success


def test_wrap_angle():
    np.testing.assert_allclose(
        wrap_angle([math.pi, -math.pi, 3 * math.pi / 2, 0.1]),
        [-math.pi, -math.pi, -math.pi / 2, 0.1],
    )


def test_encoding_round_trip(task):
    enc = PolicyEncoding(task.robot.tau_limits, task.duration)
    p = initial_policy(task)
    back = enc.decode(enc.encode(p))
    np.testing.assert_allclose(back.to_vector(), p.to_vector(), rtol=1e-12)
    # Gains are clipped to their bounds.
    z = enc.encode(p)
    z[6:9] = 5.0
    assert np.all(enc.decode(z).kd1 <= 10 * task.robot.tau_limits + 1e-9)


def test_task_encoding_fixes_the_second_reference_at_upright(task):
    enc = PolicyEncoding.for_task(task)
    z = enc.encode(initial_policy(task))
    z[9:12] += 0.3  # a q_ref2 off upright is put back there
    assert np.array_equal(enc.decode(z).q_ref2, task.q_goal)
    # ... and so are the second phase's gains: 10 parameters are searched, not 19.
    assert enc.free.sum() == 10 and not enc.free[9:18].any()
    np.testing.assert_allclose(
        enc.decode(z).kp2, task.robot.tau_limits * 10 ** np.array(PHASE2_LOG_GAINS[:3])
    )
    free = PolicyEncoding.for_task(task, search_ref2=True, search_gains2=True)
    assert free.free.all()
    np.testing.assert_allclose(free.decode(z).q_ref2, task.q_goal + 0.3)


def test_short_seeded_search_improves_cost(short_task):
    start = initial_policy(short_task)
    c0 = lift_cost(rollout(start, short_task, kinematics=False), short_task)
    res = policy_search(short_task, budget=49, seed=3, popsize=8, curriculum=(), progress=False)
    assert res.evaluations == 49
    assert res.cost < c0 - 1e-3
    assert np.all(np.diff(res.history) <= 0)
    # The reported cost is the cost of the returned policy.
    assert lift_cost(rollout(res.policy, short_task, kinematics=False), short_task) == (
        pytest.approx(res.cost, rel=1e-12)
    )
    again = policy_search(short_task, budget=49, seed=3, popsize=8, curriculum=(), progress=False)
    assert again.policy == res.policy  # seeded: bit-for-bit repeatable


def test_continuation_stays_at_a_payload_until_it_is_lifted(short_task):
    """The 0.6 s episode cannot be met: the search never moves past its first stage."""
    res = policy_search(
        short_task, budget=30, seed=1, popsize=4, curriculum=(0.0, 3.0), progress=False
    )
    assert res.curriculum == (0.0,) and res.lifted == ()
    assert np.all(res.stage_payloads == 0.0)
    assert len(res.history_rollouts) == len(res.history)
    assert np.all(np.diff(res.history_rollouts) > 0)
    # The returned policy and its cost are measured at the task's own payload.
    assert lift_cost(rollout(res.policy, short_task, kinematics=False), short_task) == (
        pytest.approx(res.cost, rel=1e-12)
    )


def test_payload_curriculum():
    assert payload_curriculum(6.5) == tuple(np.arange(1, 13) * 0.5)
    assert payload_curriculum(0.5) == () and payload_curriculum(7.0, step=1.0)[-1] == 6.0


def test_random_search_improves_and_workers_do_not_change_result(short_task):
    kw = {"budget": 17, "seed": 5, "method": "random", "popsize": 4, "curriculum": ()}
    serial = policy_search(short_task, progress=False, **kw)
    parallel = policy_search(short_task, workers=2, progress=False, **kw)
    assert parallel.policy == serial.policy
    start = lift_cost(rollout(initial_policy(short_task), short_task, kinematics=False), short_task)
    assert serial.cost < start - 1e-3


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"method": "annealing"}, "method must be one of"),
        ({"budget": 0}, "budget must be a positive"),
        ({"workers": 0}, "workers must be a positive integer"),
        ({"sigma": -1.0}, "sigma must be positive"),
    ],
)
def test_search_bad_arguments(short_task, kwargs, match):
    with pytest.raises(ValueError, match=match):
        policy_search(short_task, progress=False, **kwargs)


def test_task_needs_planar_robot_and_sane_window():
    with pytest.raises(ValueError, match="hold"):
        LiftTask(chiacchio3(), duration=1.0, hold=2.0)
    with pytest.raises(ValueError, match="hold_rate must be a finite non-negative number"):
        LiftTask(chiacchio3(), hold_rate=-1.0)
    with pytest.raises(ValueError, match="approach_time_weight"):
        LiftTask(chiacchio3(), approach_time_weight=math.nan)


# ----------------------------------------------------------------------- CLI
def test_cli_lift_writes_policy_with_provenance(tmp_path, capsys):
    out = tmp_path / "run"
    argv = "lift --seed 2 --out {} --budget 3 --workers 1 --quiet".split()
    argv[4] = str(out)
    rc = main(argv)
    assert rc == 0
    data = json.loads((out / "policy.json").read_text())
    learn = data["learning"]
    assert learn["seed"] == 2 and learn["budget"] == 3 and learn["method"] == "cmaes"
    assert learn["command"].startswith("dynmanip lift --payload 6.5 --seed 2")
    assert "--budget 3" in learn["command"]
    assert isinstance(data["success"], bool) and math.isfinite(data["cost"])
    assert data["payload_kg"] == 6.5
    p = SwitchingPDPolicy.from_json(out / "policy.json")
    assert p.n == 3
    assert (out / "learning_curve.csv").exists()
    printed = capsys.readouterr().out
    assert "rollouts" in printed
    # Three rollouts do not lift 6.5 kg: the CLI says so, and what makes the lift hard.
    assert "does NOT meet" in printed and "no policy found that lifts 6.5 kg" in printed
    assert "can hold the top link only within 6.9 deg of vertical" in printed


def test_static_limits_are_the_gravity_torques_of_the_stretched_arm():
    from dynmanip.lift import static_limits
    from dynmanip.robot import CHIACCHIO3_LENGTHS, CHIACCHIO3_MASSES

    ls, m, g, mp = np.array(CHIACCHIO3_LENGTHS), np.array(CHIACCHIO3_MASSES), 9.81, 6.5
    # joint 1 holds every body at its horizontal distance from the base
    centres = np.cumsum(ls) - ls / 2
    base = g * (m @ centres + mp * ls.sum())
    lim = static_limits(LiftTask(chiacchio3(payload=mp)))
    assert lim.base_torque_horizontal == pytest.approx(base, rel=1e-6)
    # the last joint holds link 3 and the payload tilted by a: 4 = g (m3 l3 / 2 + mp l3) sin a
    tilt = math.degrees(math.asin(4.0 / (g * (m[2] * ls[2] / 2 + mp * ls[2]))))
    assert lim.top_tilt_deg == pytest.approx(tilt, rel=1e-9) and 6.8 < tilt < 7.0
    assert static_limits(LiftTask(chiacchio3(payload=0.0))).top_tilt_deg == 90.0


def _one_error_line(capsys):
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "error" in err
    return err


def test_cli_negative_payload(tmp_path, capsys):
    rc = main(["lift", "--payload", "-1", "--out", str(tmp_path), "--budget", "5"])
    assert rc == 2
    assert "--payload must be a finite non-negative" in _one_error_line(capsys)


def test_cli_diverging_simulation_is_one_line(capsys):
    """An absurd payload makes the integrator diverge: a clear error, not a traceback."""
    from importlib import resources

    policy = resources.files("dynmanip").joinpath("data", "case_c_policy.json")
    rc = main(["lift", "--payload", "1e6", "--check", str(policy)])
    assert rc == 2
    assert "simulation diverged" in _one_error_line(capsys)


def test_cli_unknown_robot(tmp_path, capsys):
    rc = main(["lift", "--robot", "puma", "--out", str(tmp_path), "--budget", "5"])
    assert rc == 2
    assert "unknown robot 'puma'" in _one_error_line(capsys)


def test_cli_needs_out(capsys):
    assert main(["lift", "--budget", "5"]) == 2
    assert "--out DIR is required" in _one_error_line(capsys)


@pytest.mark.parametrize(
    "mutate, match",
    [
        (lambda d: d["policy"].pop("kp1"), "missing parameter"),
        (lambda d: d["policy"].__setitem__("t_switch", None), "t_switch must be a number"),
    ],
)
def test_cli_check_bad_policy_file(tmp_path, capsys, mutate, match):
    data = initial_policy(LiftTask(chiacchio3(payload=6.5))).to_dict()
    mutate(data)
    path = tmp_path / "p.json"
    path.write_text(json.dumps(data))
    assert main(["lift", "--check", str(path)]) == 2
    assert match in _one_error_line(capsys)


def test_cli_check_non_finite_literal(tmp_path, capsys):
    data = initial_policy(LiftTask(chiacchio3(payload=6.5))).to_dict()
    text = json.dumps(data).replace('"t_switch": 0.5', '"t_switch": Infinity')
    path = tmp_path / "p.json"
    path.write_text(text)
    assert main(["lift", "--check", str(path)]) == 2
    assert "t_switch must be finite" in _one_error_line(capsys)


def test_short_search_reaches_the_goal_of_an_easier_task():
    """A 2 kg payload and a 3 s episode (half a second of hold), searched directly from the
    crude start, which fails: a 480-rollout search must find a policy that meets the 3 deg
    criterion, and stop there (seeds 1-3 took 457, 169 and 217 rollouts when this was
    written)."""
    task = LiftTask(chiacchio3(payload=2.0), duration=3.0, hold=0.5)
    assert task.angle_tol == pytest.approx(math.radians(3.0))
    assert not lift_success(rollout(initial_policy(task), task, kinematics=False), task).success
    res = policy_search(task, budget=480, seed=3, popsize=12, progress=False, polish=0)
    assert res.success.success and res.first_success is not None
    assert res.evaluations < 480  # it stopped at the goal
    # The second phase drives to upright with the fixed gains.
    assert np.array_equal(res.policy.q_ref2, task.q_goal)
    L = task.robot.tau_limits
    np.testing.assert_allclose(res.policy.kd2, L * 10 ** np.array(PHASE2_LOG_GAINS[3:]))


def test_ctrl_c_keeps_the_best_policy_so_far(short_task):
    """A KeyboardInterrupt mid-search (here from the callback) ends it with the best so far."""
    calls = []

    def stop(evals, best, gen_best, step):
        calls.append(best)
        if len(calls) == 2:
            raise KeyboardInterrupt

    res = policy_search(
        short_task, budget=400, seed=0, popsize=4, curriculum=(), progress=False, callback=stop
    )
    assert res.interrupted and res.evaluations == 9 and len(res.history) == 2
    assert res.cost == pytest.approx(calls[-1], rel=1e-9)


def test_cli_ctrl_c_writes_the_best_policy(tmp_path, monkeypatch, capsys):
    import dynmanip.lift._search as search

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(search._Continuation, "_stage", interrupted)
    out = tmp_path / "run"
    rc = main(["lift", "--seed", "1", "--out", str(out), "--budget", "50", "--workers", "1"])
    assert rc == 130
    data = json.loads((out / "policy.json").read_text())
    assert data["learning"]["interrupted"] is True
    assert "interrupted" in capsys.readouterr().out


def test_hold_decay_rate_is_the_decay_of_a_simulated_hold(task):
    """The linearized rate predicts how fast a small error dies out under the second phase's
    PD (here gains that an unconstrained search found: they settle at about 0.76 /s, too
    slowly for the hold window, and the search's penalty says so)."""
    from dynmanip.lift import hold_decay_rate, hold_penalty

    kp, kd = np.array([3162.0, 169.5, 141.9]), np.array([531.0, 86.0, 24.8])
    rate = float(hold_decay_rate(task, kp[None], kd[None])[0])
    up = task.q_goal
    p = SwitchingPDPolicy(up, kp, kd, up, kp, kd, 0.0)
    traj = simulate(task.robot, p, up + np.array([0.0, 0.01, -0.01]), duration=4.0, dt=task.dt)
    err = np.linalg.norm(wrap_angle(traj.q - up), axis=1)
    late = traj.t >= 2.0
    slope = -np.polyfit(traj.t[late], np.log(err[late]), 1)[0]
    assert slope == pytest.approx(rate, rel=0.05)
    assert rate < task.hold_rate
    theta = p.to_vector()[None]
    assert hold_penalty(task, theta)[0] > 0.5
    stiff = SwitchingPDPolicy(up, kp, kd, up, 2 * kp, kd, 0.0).to_vector()[None]
    assert hold_decay_rate(task, 2 * kp[None], kd[None])[0] > rate
    assert hold_penalty(task, stiff)[0] < hold_penalty(task, theta)[0]
