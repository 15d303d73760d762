"""Case study C's lift: a switching-PD policy, the task, and the search that learns it.

* :class:`SwitchingPDPolicy` -- two sets of joint PD controllers and a switch
  time (the policy of the paper's reference [12]), with its JSON file format;
* :class:`LiftTask`, :func:`lift_success`, :func:`lift_cost`, :func:`rollout` --
  raise a planar arm with a payload from hanging to upright and hold it;
* :func:`policy_search` -- direct policy search (CMA-ES or the random search
  of [12]) through a payload continuation, over the normalized parameters of
  :class:`PolicyEncoding`; :class:`CMAES` is the optimizer.  Each generation's
  rollouts are simulated at once on the closed-form dynamics of the planar
  chain (``_batch``), checked against :func:`rollout`.

The simulation itself is :func:`dynmanip.simulation.simulate` (any robot, any
policy); the reproduction of the paper's Figures 5 and 6 is
:mod:`dynmanip.studies.case_c`.
"""

from ..robot import wrap_angle
from ._cmaes import CMAES
from ._control import POLICY_FORMAT, SwitchingPDPolicy
from ._encoding import GAIN_LOG_MIN, KD_LOG_MAX, KP_LOG_MAX, PHASE2_LOG_GAINS, PolicyEncoding
from ._search import (
    BOUND_PENALTY,
    HOLD_PENALTY,
    METHODS,
    SearchResult,
    check_search_size,
    hold_penalty,
    policy_search,
)
from ._task import (
    LiftTask,
    StaticLimits,
    SuccessReport,
    hold_decay_rate,
    holding_gains,
    initial_policy,
    lift_cost,
    lift_success,
    payload_curriculum,
    rollout,
    static_limits,
    upright_stiffness,
    with_payload,
)

__all__ = [
    "BOUND_PENALTY",
    "CMAES",
    "GAIN_LOG_MIN",
    "HOLD_PENALTY",
    "KD_LOG_MAX",
    "KP_LOG_MAX",
    "LiftTask",
    "METHODS",
    "PHASE2_LOG_GAINS",
    "POLICY_FORMAT",
    "PolicyEncoding",
    "SearchResult",
    "StaticLimits",
    "SuccessReport",
    "SwitchingPDPolicy",
    "check_search_size",
    "hold_decay_rate",
    "hold_penalty",
    "holding_gains",
    "initial_policy",
    "lift_cost",
    "lift_success",
    "payload_curriculum",
    "policy_search",
    "rollout",
    "static_limits",
    "upright_stiffness",
    "with_payload",
    "wrap_angle",
]
