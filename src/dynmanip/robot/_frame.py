"""The task frame at one configuration: its pose, Jacobian, J_dot qd, and points for drawing.

:class:`FrameKinematics` is the part of :class:`~dynmanip.robot.Robot` that
evaluates the frame (and, for drawing, the joints and named links) at a single
configuration through pinocchio; the stacked terms of many states are
:meth:`Robot.batch_terms`.  It reads the Robot's pinocchio model and data and
its task rows (:mod:`._task`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._models import frame_index

__all__ = ["FrameKinematics"]


class FrameKinematics:
    """Single-configuration kinematics of a :class:`~dynmanip.robot.Robot`'s task frame."""

    def _pose(self, placement) -> NDArray[np.float64]:
        """The frame's position and orientation (rotation vector), shape (6,)."""
        return np.concatenate((placement.translation, self._pin.log3(placement.rotation)))

    def position(self, q: ArrayLike) -> NDArray[np.float64]:
        """Task vector x(q), shape (m,): the frame position along the linear axes, and the
        rotation vector of its orientation along the angular ones (see the module notes)."""
        pin, data = self._pin, self._data
        pin.forwardKinematics(self._model, data, self._q(q))
        placement = pin.updateFramePlacement(self._model, data, self._frame_id)
        if self._linear:
            return placement.translation[self._rows].copy()
        return self._pose(placement)[self._rows]

    def jacobian(self, q: ArrayLike) -> NDArray[np.float64]:
        """Task Jacobian J(q), shape (m, n), Eq. (2): rows of the frame Jacobian."""
        J6 = self._pin.computeFrameJacobian(
            self._model, self._data, self._q(q), self._frame_id, self._lwa
        )
        # pinocchio returns a (6,) vector, not a (6, 1) matrix, for a one-joint arm
        return np.array(J6).reshape(6, self.n)[self._rows]

    def jdot_qdot(self, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]:
        """Classical acceleration of the frame at zero joint acceleration, shape (m,).

        This is the J_dot(q, qd) qd term of Eq. (3), linear and angular rows.
        """
        q, qd = self._q(q), self._qd(qd)
        pin, data = self._pin, self._data
        pin.forwardKinematics(self._model, data, q, qd, self._zeros)
        acc = pin.getFrameClassicalAcceleration(self._model, data, self._frame_id, self._lwa)
        return np.array(acc.vector)[self._rows]

    def link_points(self, q: ArrayLike) -> NDArray[np.float64]:
        """World positions of the joints and the end-effector, shape (joints + 1, 3).

        Row ``i`` is the origin of the model's joint ``i`` (``n`` of them, plus
        any mimic joints); the last row is the end-effector frame.  Used to
        draw the arm.
        """
        pin, data = self._pin, self._data
        pin.forwardKinematics(self._model, data, self._q(q))
        pin.updateFramePlacements(self._model, data)
        pts = [np.array(data.oMi[j].translation) for j in range(1, self._model.njoints)]
        pts.append(np.array(data.oMf[self._frame_id].translation))
        return np.array(pts)

    def frame_placements(self, q: ArrayLike, frames: Sequence[str]) -> NDArray[np.float64]:
        """World placements of the named frames (links, joints) at ``q``, shape (k, 4, 4).

        Each is a homogeneous transform (rotation and translation in m) from
        the frame to the world; a link wins over a joint of the same name.
        Used to place a URDF's visual meshes.
        """
        pin, data, model = self._pin, self._data, self._model
        ids = [frame_index(model, name) for name in frames]
        pin.forwardKinematics(model, data, self._q(q))
        out = np.empty((len(ids), 4, 4))
        for k, fid in enumerate(ids):
            out[k] = pin.updateFramePlacement(model, data, fid).homogeneous
        return out
