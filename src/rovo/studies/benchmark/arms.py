r"""The arms of the estimator benchmark: each a nominal model for the estimators and a MuJoCo plant.

Every arm is simulated by MuJoCo from a URDF (:class:`~rovo.sim.MujocoPlant`),
so all four are integrated by the same physics engine and can be perturbed
the same way (:func:`perturb_plant`). The estimators and the controller are
handed the *nominal* model:

* ``puma560-2dof`` — the thesis's PUMA 2-DOF (3.5.1). The estimators get the
  analytic model (``rovo.models.load("puma560-2dof")``); MuJoCo simulates the
  URDF of the same arm shipped with rovo (``rovo.models.load_urdf("puma560-2dof")``) (its link parameters solved
  from the lumped constants, the motor inertias 4.71 and 0.83 kg·m² as
  armature, damping 27.6 and 4.54 N·m·s/rad), which agrees with the analytic
  model to 1e-9 (``tests/models/test_urdf.py``);
* ``ur5``, ``panda`` — example-robot-data's URDFs with their own damping
  (0 and 0.003 N·m·s/rad): not stiff at 250 Hz or 1 kHz;
* ``xarm7`` — the stiff light-wrist arm: example-robot-data's xArm7 with its
  own joint damping (10, 10, 5, 5, 5, 2, 2 N·m·s/rad) on links of 0.2–2.4 kg,
  :math:`\Delta\rho(H^{-1}F)` ≈ 59 at 250 Hz and 15 at 1 kHz, where an
  explicit observer update diverges.

``observer_K`` is the untuned gain the README gives the thesis observer
(20 1/s on the PUMA, 10 1/s on URDF arms); ``center`` and ``amplitude``
place the benchmark's motions inside the joint limits.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from rovo.models import load, load_urdf

__all__ = ["ARMS", "Arm", "get_arm", "perturb_plant"]


@dataclass(frozen=True)
class Arm:
    """One arm of the benchmark.

    Attributes
    ----------
    name : str
        ``"puma560-2dof"`` or an ``example-robot-data`` short name.
    center : tuple of float
        Middle of the benchmark's motions (rad).
    amplitude : float
        Largest excursion of the motions from ``center`` (rad).
    observer_K : float
        The README's untuned gain of the thesis observer (1/s).
    """

    name: str
    center: tuple[float, ...]
    amplitude: float
    observer_K: float

    @property
    def n_dof(self) -> int:
        return len(self.center)

    def model(self):
        """The nominal model the estimators and the controller use (cached per process)."""
        return _nominal_model(self.name)

    def plant(self):
        """A fresh MuJoCo plant of the arm (unperturbed; see :func:`perturb_plant`)."""
        from rovo.sim import MujocoPlant

        return MujocoPlant(_plant_model(self.name))


ARMS = {
    "puma560-2dof": Arm("puma560-2dof", tuple(np.deg2rad([45.0, 60.0]).tolist()), 0.5, 20.0),
    "ur5": Arm("ur5", (0.0, -1.2, 1.5, -1.8, -1.57, 0.0), 0.4, 10.0),
    "panda": Arm("panda", (0.0, -0.8, 0.0, -2.2, 0.0, 1.6, 0.8), 0.4, 10.0),
    "xarm7": Arm("xarm7", (0.0, 0.6, 0.0, 1.2, 0.0, 1.0, 0.0), 0.4, 10.0),
}


def get_arm(name: str) -> Arm:
    """The arm ``name`` of :data:`ARMS` (``ValueError`` listing the names otherwise)."""
    if name not in ARMS:
        raise ValueError(f"arm must be one of {', '.join(ARMS)}, got {name!r}")
    return ARMS[name]


@functools.lru_cache(maxsize=None)
def _nominal_model(name: str):
    """The catalogue's model of the arm (the PUMA's analytic one)."""
    return load(name)


@functools.lru_cache(maxsize=None)
def _plant_model(name: str):
    """The catalogue's URDF model of the arm, which MuJoCo simulates."""
    return load_urdf(name)


def perturb_plant(plant, rng: np.random.Generator, *, mass: float = 0.2, com: float = 0.01, inertia: float = 0.3,
                  coulomb=None) -> dict:
    """Perturb a :class:`~rovo.sim.MujocoPlant` in place: the "true" arm differs from the nominal model.

    Every body with mass gets its mass scaled by :math:`1 + \\text{mass}\\cdot u`,
    its centre of mass moved by ``com`` · u (m) along each axis of its frame and
    its principal inertias scaled by :math:`1 + \\text{inertia}\\cdot u` (one
    factor per body, so the triangle inequality still holds), each ``u`` drawn
    uniformly from [-1, 1] by ``rng``. ``coulomb`` (N·m per joint, optional)
    becomes MuJoCo's dry friction (``frictionloss``), which sticks at rest.
    Returns what was drawn (factors and shifts per body).
    """
    import mujoco

    m = plant.mj_model
    drawn = {}
    for b in range(1, m.nbody):
        if m.body_mass[b] <= 0:
            continue
        fm, fi = 1.0 + mass * rng.uniform(-1, 1), 1.0 + inertia * rng.uniform(-1, 1)
        shift = com * rng.uniform(-1, 1, 3)
        m.body_mass[b] *= fm
        m.body_inertia[b] *= fi
        m.body_ipos[b] += shift
        drawn[mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b)] = {"mass": fm, "inertia": fi, "com": shift.tolist()}
    if coulomb is not None:
        m.dof_frictionloss[plant.dof_index] = np.broadcast_to(np.asarray(coulomb, dtype=float), (plant.model.n_dof,))
    mujoco.mj_setConst(m, mujoco.MjData(m))
    return drawn
