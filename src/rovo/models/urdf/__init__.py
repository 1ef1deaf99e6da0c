r"""Any serial arm from its URDF file, through Pinocchio (the ``urdf`` extra: ``pin``).

:func:`from_urdf` reads a URDF description and returns a :class:`UrdfModel`
that satisfies the same contract as the analytic models of
:mod:`rovo.models` (:class:`~rovo.models.base.ArmModel`): the rigid-body
dynamics (2.8)

.. math::

    H(q)\ddot q + C(q, \dot q)\dot q + F\dot q + \tau_c(\dot q) + g(q) = \tau ,

with

* :math:`H(q)` from the composite-rigid-body algorithm (``pin.crba``) plus the
  motor inertia (``armature``, kg·m²) on its diagonal,
  :math:`H = H_{rb} + \mathrm{diag}(I_m)`;
* :math:`C(q, v)` from ``pin.computeCoriolisMatrix``. On a kinematic tree of
  one-degree-of-freedom joints this is the Christoffel-form matrix (the tests
  check Property 3, :math:`C(q,x)\xi = C(q,\xi)x`, and Property 4 on every
  arm they load, and equality with the analytic PUMA model to 1e-9);
* :math:`g(q)` from ``pin.computeGeneralizedGravity`` (gravity 9.81 m/s²
  along :math:`-z` of the URDF's root frame);
* viscous friction :math:`F = \mathrm{diag}(f_j)` (N·m·s/rad or N·s/m), from
  the URDF's ``<dynamics damping="...">`` or the ``damping`` argument;
* optional Coulomb friction, smoothed so that the dynamics stay differentiable,

  .. math::

      \tau_{c,j}(\dot q_j) = f_{c,j}\tanh(\dot q_j / v_s),

  with :math:`f_{c,j}` from ``<dynamics friction="...">`` (N·m) and the
  smoothing velocity :math:`v_s` (``coulomb_velocity``, rad/s). Below
  :math:`v_s` the friction is a steep viscous term of slope
  :math:`f_{c,j}/v_s`, which is what makes a friction model stiff; off by
  default.

Forward dynamics (the observer's :math:`\psi` of (3.2b)) is Pinocchio's
articulated-body algorithm ``pin.aba`` on the torque less the friction. The
batched functions accept leading batch axes like the analytic models, but loop
over the batch in Python (one Pinocchio call per sample): use them for
studies of a few runs, not for thousand-seed batches.

**Parameters (Property 5).** Pinocchio's joint-torque regressor
(``pin.computeJointTorqueRegressor``) is linear in ten inertial parameters per
link, :math:`\pi_j = [m, mc_x, mc_y, mc_z, I_{xx}, I_{xy}, I_{yy}, I_{xz},
I_{yz}, I_{zz}]` (kg, kg·m, kg·m², the rotational inertia about the origin of
the joint's frame). The model's parameter vector is

.. math::

    \theta = [\pi_1, \dots, \pi_n,\ f_1..f_n,\ f_{c,1}..f_{c,n},\ I_{m,1}..I_{m,n},\ \pi_p],

where :math:`\pi_p` are the ten parameters of a **payload** rigidly attached to
``payload_link`` (expressed in that link's frame, about its origin; nominal
value zero). They are the ``unknown`` parameters an adaptive law estimates,
so ``rovo.AdaptiveObserver`` and the adaptive tracking law work on any URDF
arm with an unknown payload. The regressor of the 2.14b form with
:math:`x \ne \xi` uses the symmetry of the Christoffel form,
:math:`C(q,x)\xi = \tfrac14[c(x+\xi) - c(x-\xi)]`, :math:`c(v) = C(q,v)v`.

**Joints.** Revolute and prismatic joints are the model's degrees of freedom,
in the URDF's tree order (Pinocchio's). Continuous joints are revolute joints
without position limits. Fixed joints are merged into their parent body.
Joints listed in ``locked_joints`` and every joint of a ``<mimic>`` pair
(e.g. a gripper's fingers) are made fixed at a locked position (0 if within
the joint's limits, else the middle of its range). Floating and planar joints
are rejected. Position, velocity and effort limits are read into
:attr:`UrdfModel.q_min`, :attr:`~UrdfModel.q_max`, :attr:`~UrdfModel.v_max`
and :attr:`~UrdfModel.tau_max`; the dynamics do not enforce them (the MuJoCo
plant of :mod:`rovo.sim` does).

**Kinematics.** :meth:`UrdfModel.jacobian` and :meth:`UrdfModel.jacobian_dot`
at any frame of the model (a URDF link or joint name), the six rows being the
linear then the angular velocity of the frame in axes parallel to the root
frame (Pinocchio's ``LOCAL_WORLD_ALIGNED``), so that
:math:`\dot p = J_{1:3}\dot q`, :math:`\ddot p = J_{1:3}\ddot q + \dot
J_{1:3}\dot q`.

>>> import rovo                                                        # doctest: +SKIP
>>> arm = rovo.models.from_urdf(rovo.models.urdf.example_robot("ur5"))  # doctest: +SKIP
>>> obs = rovo.ReducedOrderObserver(arm, K=10.0).stream(dt=0.002)      # doctest: +SKIP
"""

from rovo.models.urdf.inertia import INERTIAL_NAMES, payload_parameters
from rovo.models.urdf.loading import from_urdf, moving_joint_names
from rovo.models.urdf.model import UrdfModel
from rovo.models.urdf.robots import EXAMPLE_ROBOTS, example_robot, example_robot_data_dir  # noqa: F401  (EXAMPLE_ROBOTS: public, not in __all__)

__all__ = [
    "INERTIAL_NAMES",
    "UrdfModel",
    "example_robot",
    "example_robot_data_dir",
    "from_urdf",
    "moving_joint_names",
    "payload_parameters",
]
