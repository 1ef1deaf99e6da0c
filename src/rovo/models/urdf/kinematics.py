r"""Kinematics of a :class:`~rovo.models.urdf.model.UrdfModel`: frame placements and Jacobians, through Pinocchio."""

from __future__ import annotations

import numpy as np


class KinematicsMixin:
    """Kinematics methods of :class:`~rovo.models.urdf.model.UrdfModel` (uses its ``_pin``, ``_loop``, ``_check``)."""

    def _frame_id(self, frame):
        frame = self.frame if frame is None else frame
        m = self._models[0]
        if not isinstance(frame, str) or not m.existFrame(frame):
            names = [f.name for f in m.frames][1:]
            raise ValueError(f"frame must be a frame of the model (a URDF link or joint), got {frame!r}; frames: {names}")
        return m.getFrameId(frame)

    def frame_placement(self, q, frame=None) -> np.ndarray:
        """Homogeneous transform of ``frame`` in the root frame, shape ``(..., 4, 4)``."""
        pin, fid = self._pin, self._frame_id(frame)

        def placement(m, d, q):
            pin.framesForwardKinematics(m, d, q)
            return d.oMf[fid].homogeneous

        return self._loop(placement, [self._check(q, "q")], (4, 4))

    def forward_kinematics(self, q, frame=None) -> np.ndarray:
        """Position of ``frame`` (default :attr:`frame`) in the root frame (m), shape ``(..., 3)``."""
        return self.frame_placement(q, frame)[..., :3, 3]

    @property
    def has_kinematics(self) -> bool:
        """URDF arms have kinematics at every frame."""
        return True

    def jacobian(self, q, frame=None) -> np.ndarray:
        r"""Frame Jacobian, shape ``(..., 6, n)``: rows (linear; angular) velocity in root-aligned axes."""
        pin, fid, n = self._pin, self._frame_id(frame), self.n_dof
        ref = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        return self._loop(lambda m, d, q: pin.computeFrameJacobian(m, d, q, fid, ref), [self._check(q, "q")], (6, n))

    def jacobian_dot(self, q, v, frame=None) -> np.ndarray:
        r""":math:`\dot J(q, \dot q)` of :meth:`jacobian`, shape ``(..., 6, n)``."""
        pin, fid, n = self._pin, self._frame_id(frame), self.n_dof
        ref = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

        def jdot(m, d, q, v):
            pin.computeJointJacobiansTimeVariation(m, d, q, v)
            pin.updateFramePlacements(m, d)
            return pin.getFrameJacobianTimeVariation(m, d, fid, ref)

        return self._loop(jdot, [self._check(q, "q"), self._check(v, "v")], (6, n))
