"""The switching PD policy: control law, clipping, vector and JSON round trips, bad files."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from dynmanip.lift import POLICY_FORMAT, SwitchingPDPolicy


@pytest.fixture
def policy():
    return SwitchingPDPolicy(
        q_ref1=[-2.0, 1.0, 0.5],
        kp1=[100.0, 50.0, 5.0],
        kd1=[10.0, 5.0, 0.5],
        q_ref2=[math.pi / 2, 0.0, 0.0],
        kp2=[2000.0, 600.0, 80.0],
        kd2=[300.0, 90.0, 12.0],
        t_switch=0.8,
    )


def test_control_law_switches_at_t_switch(policy):
    q = np.array([-1.0, 0.2, -0.1])
    qd = np.array([0.5, -1.0, 2.0])
    before = policy(0.79, q, qd)
    np.testing.assert_allclose(before, policy.kp1 * (policy.q_ref1 - q) - policy.kd1 * qd)
    after = policy(0.8, q, qd)
    np.testing.assert_allclose(after, policy.kp2 * (policy.q_ref2 - q) - policy.kd2 * qd)
    assert policy.phase(0.79) == 1 and policy.phase(0.8) == 2


def test_torque_is_clipped_when_limits_given(policy):
    limited = policy.with_limits([-100.0, -30.0, -4.0], [100.0, 30.0, 4.0])
    tau = limited(1.0, np.array([-1.0, 0, 0]), np.zeros(3))
    np.testing.assert_allclose(tau, [100.0, 0.0, 0.0])
    tau = limited(1.0, np.array([math.pi / 2, 1.0, -1.0]), np.zeros(3))
    np.testing.assert_allclose(tau, [0.0, -30.0, 4.0])


def test_position_error_is_taken_modulo_two_pi_when_asked(policy):
    wrapped = SwitchingPDPolicy(**{**_fields(policy), "wrap": True})
    q = policy.q_ref2 + np.array([2 * math.pi, -2 * math.pi, 0.1])
    np.testing.assert_allclose(wrapped(1.0, q, np.zeros(3)), [0.0, 0.0, -8.0], atol=1e-9)
    np.testing.assert_allclose(
        policy(1.0, q, np.zeros(3)), policy.kp2 * (policy.q_ref2 - q), atol=1e-9
    )
    assert wrapped != policy
    policy = wrapped
    # A 3 rad error stays 3 rad; 3.5 rad is the same posture as -2.78 rad.
    q = policy.q_ref2 - np.array([3.0, 3.5, 0.0])
    tau = policy(1.0, q, np.zeros(3))
    np.testing.assert_allclose(tau[:2], policy.kp2[:2] * np.array([3.0, 3.5 - 2 * math.pi]))


def test_vector_round_trip(policy):
    theta = policy.to_vector()
    assert theta.shape == (19,)
    assert SwitchingPDPolicy.from_vector(theta, 3) == policy


def test_json_round_trip(policy, tmp_path):
    p = SwitchingPDPolicy(**{**_fields(policy), "metadata": {"seed": 7, "note": "x"}})
    path = p.to_json(tmp_path / "p.json")
    data = json.loads(path.read_text())
    assert data["format"] == POLICY_FORMAT and data["seed"] == 7
    back = SwitchingPDPolicy.from_json(path)
    assert back == p
    assert back.metadata["seed"] == 7


def _fields(p):
    return {k: getattr(p, k) for k in ("q_ref1", "kp1", "kd1", "q_ref2", "kp2", "kd2", "t_switch")}


def _write(tmp_path, data, name="bad.json"):
    path = tmp_path / name
    path.write_text(json.dumps(data) if not isinstance(data, str) else data)
    return path


@pytest.mark.parametrize(
    "mutate, match",
    [
        (lambda d: d["policy"].pop("kd2"), "missing parameter.*kd2"),
        (lambda d: d["policy"].pop("t_switch"), "missing parameter.*t_switch"),
        (lambda d: d["policy"].__setitem__("kp1", [1.0, float("nan"), 2.0]), "kp1 must contain"),
        (lambda d: d["policy"].__setitem__("t_switch", float("inf")), "t_switch must be finite"),
        (lambda d: d["policy"].__setitem__("q_ref2", [0.0, 1.0]), "same length"),
        (lambda d: d["policy"].__setitem__("kp2", [-1.0, 1.0, 1.0]), "kp2 must be non-negative"),
        (lambda d: d["policy"].__setitem__("kd1", None), "kd1 is missing"),
        (lambda d: d["policy"].__setitem__("kd1", "fast"), "kd1 must be"),
        (lambda d: d.__setitem__("format", "other/1"), "policy format must be"),
        (lambda d: d.pop("policy"), "no 'policy' object"),
        (lambda d: d["policy"].__setitem__("wrap", "yes"), "wrap must be true or false"),
        (lambda d: d["policy"].__setitem__("t_switch", 10**400), "t_switch must be a number"),
        (lambda d: d["policy"].__setitem__("kp1", [10**400, 1, 1]), "kp1 must be a list"),
        (lambda d: d["policy"].__setitem__("t_switch", "1.0"), "t_switch must be a number"),
        (lambda d: d["policy"].__setitem__("kp1", [True, 1, 1]), "kp1 must be a list"),
    ],
)
def test_bad_policy_files(policy, tmp_path, mutate, match):
    data = policy.to_dict()
    mutate(data)
    path = _write(tmp_path, data)
    with pytest.raises(ValueError, match=match):
        SwitchingPDPolicy.from_json(path)


def test_nan_literal_in_file_is_rejected_by_name(policy, tmp_path):
    text = json.dumps(policy.to_dict()).replace('"t_switch": 0.8', '"t_switch": NaN')
    with pytest.raises(ValueError, match="t_switch must be finite"):
        SwitchingPDPolicy.from_json(_write(tmp_path, text))


def test_unreadable_files(tmp_path):
    with pytest.raises(ValueError, match="cannot read policy file"):
        SwitchingPDPolicy.from_json(tmp_path / "nope.json")
    with pytest.raises(ValueError, match="not valid JSON"):
        SwitchingPDPolicy.from_json(_write(tmp_path, "{not json"))
    with pytest.raises(ValueError, match="must be a JSON object"):
        SwitchingPDPolicy.from_json(_write(tmp_path, "[1, 2]"))
    latin = tmp_path / "latin.json"
    latin.write_bytes(b'{"policy": "\xff"}')
    with pytest.raises(ValueError, match="not UTF-8"):
        SwitchingPDPolicy.from_json(latin)


def test_negative_switch_time_rejected(policy):
    with pytest.raises(ValueError, match="t_switch must be non-negative"):
        SwitchingPDPolicy(**{**_fields(policy), "t_switch": -0.1})
