"""The normalized parameter vector of a switching-PD policy, as the search sees it.

Reference postures in rad as they are; gains as ``k = L_j 10^z`` (``L_j``
the joint's torque half-range, so z = 0 is "full torque at 1 rad error" or
"at 1 rad/s"), clipped to ``GAIN_LOG_MIN <= z <= KP_LOG_MAX`` (proportional)
or ``<= KD_LOG_MAX`` (derivative); the second phase's proportional gains are
kept above :func:`~dynmanip.lift.holding_gains`, without which it cannot hold
the payload up; the switch time in s, clipped to ``[0, duration]``.  The
learned policies use raw (not wrapped) position errors, so the reference of
the base joint also says which way round the arm swings.

The second phase's gains are fixed too unless ``search_gains2=True``
(``gains2``, by default :data:`PHASE2_LOG_GAINS`, for three joints): the
second phase is the same switch to "drive everything to upright" for every
lift, so the search is over the first phase and the switch time only (10
parameters for three joints instead of 19).  Measured on the 6.5 kg lift with
the same cost and CMA-ES: searching all 16 parameters (``q_ref2`` fixed),
seeds 1-6 needed 1000 to more than 6000 rollouts, and some failed within
6000; with the second phase's gains fixed, a few hundred.

The second phase's reference posture is upright (``ref2``, the task's goal)
unless the encoding is made with ``search_ref2=True``: a phase 2 that drives
to upright holds exactly there once it has caught the payload, where a
searched reference only shifts the equilibrium it holds (measured around the
shipped policy: a 0.01 rad change of ``q_ref2[1]`` moves the final error by
about 1 deg), and three fewer parameters leave 6 n - 2 to search.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import check_vector
from ._control import SwitchingPDPolicy
from ._task import LiftTask, holding_gains

__all__ = ["GAIN_LOG_MIN", "KD_LOG_MAX", "KP_LOG_MAX", "PHASE2_LOG_GAINS", "PolicyEncoding"]

GAIN_LOG_MIN = -1.5
KP_LOG_MAX = 1.7
KD_LOG_MAX = 1.0
"""Gains are searched as ``L_j 10^z`` with ``GAIN_LOG_MIN <= z <= K*_LOG_MAX``.

The derivative gains stop at ``10 L_j`` so that the sampled PD loop stays
stable at ``dt = 1 ms`` (``K_d dt (M^-1)_jj < 2`` for the 6.5 kg payload);
stiffer derivative gains would only make the torque chatter between its
limits at the control rate."""

PHASE2_LOG_GAINS = (1.7, 0.94, 1.67, 0.57, 0.46, 0.89)
"""The second phase's gains of a three-joint lift, ``log10(kp2 / L)`` then ``log10(kd2 / L)``.

Those of the 6.5 kg policy the full 19-parameter search found (seed 3, the policy
shipped before), rounded: kp2 = 5012/261/187 N m/rad, kd2 = 372/87/31 N m s/rad for
the 100/30/4 N m limits.  Joint 1 is stiff enough to act bang-bang towards upright,
and the hold they give settles at 2.3 to 3.1 /s (:func:`~dynmanip.lift.hold_decay_rate`)
for every payload from 0 to 8 kg; ``kp2`` stays above :func:`~dynmanip.lift.holding_gains`
(clipped up to it where it is not)."""


@dataclass(frozen=True)
class PolicyEncoding:
    """Maps a normalized search vector ``z`` (length ``6 n + 1``) to a policy.

    See the module docstring for the scaling.
    """

    tau_limits: NDArray[np.float64]
    duration: float
    kp2_min: NDArray[np.float64] | None = None
    ref2: NDArray[np.float64] | None = None
    gains2: NDArray[np.float64] | None = None

    @classmethod
    def for_task(
        cls, task: LiftTask, *, search_ref2: bool = False, search_gains2: bool = False
    ) -> PolicyEncoding:
        """The encoding used for ``task``, with :func:`holding_gains` as the floor of ``kp2``,
        the second reference posture fixed at upright (unless ``search_ref2``) and the second
        phase's gains at :data:`PHASE2_LOG_GAINS` (unless ``search_gains2``, or the arm does
        not have three joints)."""
        n = task.robot.n
        fixed_gains = not search_gains2 and 2 * n == len(PHASE2_LOG_GAINS)
        return cls(
            np.asarray(task.robot.tau_limits, dtype=float),
            task.duration,
            holding_gains(task),
            None if search_ref2 else np.array(task.q_goal, dtype=float),
            np.array(PHASE2_LOG_GAINS) if fixed_gains else None,
        )

    @property
    def free(self) -> NDArray[np.bool_]:
        """Which entries of ``z`` are searched, shape (6 n + 1,): not a fixed ``q_ref2`` or
        fixed second-phase gains."""
        mask = np.ones(self.size, dtype=bool)
        if self.ref2 is not None:
            mask[3 * self.n : 4 * self.n] = False
        if self.gains2 is not None:
            mask[4 * self.n : 6 * self.n] = False
        return mask

    @property
    def n(self) -> int:
        return int(self.tau_limits.size)

    @property
    def _kp2_log_min(self) -> NDArray[np.float64]:
        if self.kp2_min is None:
            return np.full(self.n, GAIN_LOG_MIN)
        return np.clip(np.log10(self.kp2_min / self.tau_limits), GAIN_LOG_MIN, KP_LOG_MAX)

    @property
    def size(self) -> int:
        return 6 * self.n + 1

    def clip(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        n = self.n
        z = np.array(z, dtype=float)
        if self.gains2 is not None:
            z[4 * n : 6 * n] = self.gains2
        bounds = (
            (1, GAIN_LOG_MIN, KP_LOG_MAX),
            (2, GAIN_LOG_MIN, KD_LOG_MAX),
            (4, self._kp2_log_min, KP_LOG_MAX),
            (5, GAIN_LOG_MIN, KD_LOG_MAX),
        )
        for block, lower, upper in bounds:
            sl = slice(block * n, (block + 1) * n)
            z[sl] = np.clip(z[sl], lower, upper)
        z[-1] = np.clip(z[-1], 0.0, self.duration)
        if self.ref2 is not None:
            z[3 * n : 4 * n] = self.ref2
        return z

    def theta(self, Z: ArrayLike) -> NDArray[np.float64]:
        """Policy vectors (:meth:`SwitchingPDPolicy.to_vector` rows) of search vectors.

        ``Z`` is (p, 6 n + 1); returns (p, 6 n + 1), each row ``decode(Z[i]).to_vector()``.
        """
        Z = np.array(Z, dtype=float, ndmin=2)
        out = np.stack([self.clip(z) for z in Z])
        n, L = self.n, self.tau_limits
        for block in (1, 2, 4, 5):
            sl = slice(block * n, (block + 1) * n)
            out[:, sl] = L * 10.0 ** out[:, sl]
        return out

    def decode(self, z: ArrayLike) -> SwitchingPDPolicy:
        z = self.clip(check_vector("z", z, self.size))
        n, L = self.n, self.tau_limits
        b = [z[i * n : (i + 1) * n] for i in range(6)]
        return SwitchingPDPolicy(
            wrap=False,
            q_ref1=b[0],
            kp1=L * 10.0 ** b[1],
            kd1=L * 10.0 ** b[2],
            q_ref2=b[3],
            kp2=L * 10.0 ** b[4],
            kd2=L * 10.0 ** b[5],
            t_switch=float(z[-1]),
        )

    def encode(self, policy: SwitchingPDPolicy) -> NDArray[np.float64]:
        L = self.tau_limits

        def lg(k):
            return np.log10(np.maximum(k, 1e-12) / L)

        z = np.concatenate(
            [
                policy.q_ref1,
                lg(policy.kp1),
                lg(policy.kd1),
                policy.q_ref2,
                lg(policy.kp2),
                lg(policy.kd2),
                [policy.t_switch],
            ]
        )
        return self.clip(z)
