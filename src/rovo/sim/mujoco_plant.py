r"""A MuJoCo-backed plant: the arm of a URDF model, simulated by MuJoCo (the ``mujoco`` extra).

:class:`MujocoPlant` has the plant interface of :func:`rovo.simulate`,
``advance(q, v, tau, dt) -> (q, v)``, so a closed loop runs rovo's observer
and controller (on the Pinocchio model) against MuJoCo's physics, and the
trace's "true" velocity is MuJoCo's own ``qvel``.

**What is loaded.** The URDF text of the :class:`~rovo.models.urdf.UrdfModel`
(``model.mujoco_xml``): the same links, inertias, joints and joint limits,
with locked joints fixed, and without visual and collision geometry (MuJoCo
cannot open ``package://`` mesh paths, and geometry plays no part in the
dynamics of a free arm). Contacts are disabled. The joint damping, the motor
inertia (MuJoCo's ``armature``, added to the mass matrix's diagonal like
rovo's) and gravity are set from the rovo model, so both describe the same
arm. Coulomb friction, if the rovo model has it, becomes MuJoCo's
``frictionloss`` — a constraint-based dry friction, not rovo's smoothed
:math:`\tanh`, so the two differ near rest.

**Integration.** MuJoCo's ``implicitfast`` integrator (by default) with
``substeps`` steps per sampling period and the torque held (zero-order
hold, as in :class:`rovo.RK4Plant`). It treats the joint damping implicitly,
so heavily damped light links do not limit the step. Its steps are
first-order accurate: with ``substeps`` = 4 at 500 Hz (0.5 ms steps) the
state after one period differs from a fine RK4 solution by about 1e-6 rad/s
per rad/s² of acceleration. Joint limits of the URDF are enforced by
MuJoCo's soft constraints (rovo's models do not know them: keep the
motion inside the limits, see ``UrdfModel.q_min``/``q_max``).

A batch of runs, ``q`` shaped ``(B, n)``, is advanced run by run (one
``MjData`` per run).
"""

from __future__ import annotations

import numpy as np

from rovo._util.checks import finite_array, positive_scalar
from rovo.models.urdf.model import UrdfModel

__all__ = ["MujocoPlant"]

INTEGRATORS = ("implicitfast", "implicit", "Euler", "RK4")


def _import_mujoco():
    try:
        import mujoco
    except ImportError as exc:  # pragma: no cover - depends on the installation
        raise ImportError("the MuJoCo plant needs MuJoCo: pip install 'rovo[mujoco]'") from exc
    return mujoco


class MujocoPlant:
    """The arm of a :class:`~rovo.models.urdf.UrdfModel`, simulated by MuJoCo.

    Parameters
    ----------
    model : UrdfModel
        The arm; MuJoCo loads its URDF text, damping, armature and gravity.
    substeps : int
        MuJoCo steps per sampling period (timestep = ``dt / substeps``).
    integrator : {"implicitfast", "implicit", "Euler", "RK4"}
        MuJoCo's integrator.
    joint_limits : bool
        Enforce the URDF's position limits (default) or not.

    Raises
    ------
    ValueError
        If ``model`` is not a URDF model, MuJoCo cannot compile its URDF, or
        an option is invalid.
    """

    def __init__(self, model, *, substeps: int = 4, integrator: str = "implicitfast", joint_limits: bool = True):
        mujoco = _import_mujoco()
        if not isinstance(model, UrdfModel):
            raise ValueError(f"model must be a URDF model (rovo.models.from_urdf), got {model!r}")
        if isinstance(substeps, bool) or int(substeps) != substeps or substeps < 1:
            raise ValueError(f"substeps must be a positive integer, got {substeps!r}")
        if integrator not in INTEGRATORS:
            raise ValueError(f"integrator must be one of {list(INTEGRATORS)}, got {integrator!r}")
        self._mj = mujoco
        self.model = model
        self.substeps = int(substeps)
        self.integrator = integrator
        try:
            m = mujoco.MjModel.from_xml_string(model.mujoco_xml)
        except ValueError as exc:
            raise ValueError(f"model: MuJoCo cannot compile the URDF of {model.name!r}: {exc}") from exc
        n = model.n_dof
        addr = []
        for name in model.joint_names:
            jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
            if jid < 0:
                raise ValueError(f"model: MuJoCo's model of {model.name!r} has no joint {name!r}")
            addr.append((int(m.jnt_qposadr[jid]), int(m.jnt_dofadr[jid]), jid))
        if m.nq != n or m.nv != n:
            raise ValueError(f"model: MuJoCo's model has {m.nv} degrees of freedom, rovo's {n}")
        self.qpos_index = np.array([a[0] for a in addr])
        self.dof_index = np.array([a[1] for a in addr])
        m.dof_damping[self.dof_index] = model.damping
        m.dof_armature[self.dof_index] = model.armature
        m.dof_frictionloss[self.dof_index] = model.coulomb
        m.opt.gravity[:] = model.pinocchio_model.gravity.linear
        m.opt.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{integrator.upper()}")
        m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
        if not joint_limits:
            m.jnt_limited[[a[2] for a in addr]] = 0
        self.mj_model = m
        self._datas: list = []

    def _data(self, b: int):
        while len(self._datas) <= b:
            self._datas.append(self._mj.MjData(self.mj_model))
        return self._datas[b]

    def mass_matrix(self, q) -> np.ndarray:
        """MuJoCo's joint-space inertia matrix at ``q`` (for checks), ``(n, n)`` in rovo's joint order."""
        mj, m = self._mj, self.mj_model
        d = mj.MjData(m)
        d.qpos[self.qpos_index] = finite_array(q, "q", shape=(self.model.n_dof,))
        mj.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        try:
            mj.mj_fullM(m, d, M)  # MuJoCo >= 3.4
        except TypeError:
            mj.mj_fullM(m, M, d.qM)
        return M[np.ix_(self.dof_index, self.dof_index)]

    def bias(self, q, v) -> np.ndarray:
        """MuJoCo's :math:`C(q, v)v + g(q)` (``qfrc_bias``) at one state, in rovo's joint order."""
        mj, m = self._mj, self.mj_model
        n = self.model.n_dof
        d = mj.MjData(m)
        d.qpos[self.qpos_index] = finite_array(q, "q", shape=(n,))
        d.qvel[self.dof_index] = finite_array(v, "v", shape=(n,))
        mj.mj_forward(m, d)
        return d.qfrc_bias[self.dof_index].copy()

    def advance(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, dt: float):
        """State after ``dt`` seconds under constant ``tau``: ``(q, v)``, shaped like the input ``(..., n)``."""
        mj, m = self._mj, self.mj_model
        dt = positive_scalar(dt, "dt")
        m.opt.timestep = dt / self.substeps
        q, v, tau = (np.asarray(x, dtype=float) for x in (q, v, tau))
        shape = np.broadcast_shapes(q.shape, v.shape, tau.shape)
        n = self.model.n_dof
        q2, v2, t2 = (np.broadcast_to(x, shape).reshape(-1, n) for x in (q, v, tau))
        q_out, v_out = np.empty_like(q2), np.empty_like(v2)
        qi, di = self.qpos_index, self.dof_index
        for b in range(q2.shape[0]):
            d = self._data(b)
            d.qpos[qi] = q2[b]
            d.qvel[di] = v2[b]
            d.qfrc_applied[di] = t2[b]
            for _ in range(self.substeps):
                mj.mj_step(m, d)
            q_out[b] = d.qpos[qi]
            v_out[b] = d.qvel[di]
        return q_out.reshape(shape), v_out.reshape(shape)
