r"""From identified base parameters to one full parameter vector: the smallest change that reproduces them.

Base parameters (:mod:`rovo.identification.base_parameters`) fix only the
combinations :math:`\theta_B = P\theta` of the parameters estimated,
:math:`P = [I \;\; K]` in the (independent, dependent) columns. A model needs
every parameter, so the identified :math:`\hat\theta_B` is mapped to the
full vector closest to the nominal (the URDF's) one,

.. math::

    \hat\theta = \theta_{nom} + \delta, \qquad
    \delta = \arg\min_{P\delta = \hat\theta_B - P\theta_{nom}} \|D\delta\| ,

with :math:`D` the root-mean-square torque of each parameter's regressor
column on random states: the change of each parameter is measured by the
torque it makes, which does not depend on the units (kg, kg·m, kg·m²) and
leaves parameters without effect (zero columns) at their nominal values.
This is a least-norm solution, :math:`D\delta = (PD^{-1})^+(\hat\theta_B -
P\theta_{nom})`, and since every solution differs from it by a null-space
term :math:`D\delta = u_0 + Nz` (:math:`N` an orthonormal basis of the null
space of :math:`PD^{-1}`), any other solution costs :math:`\|u_0\|^2 + \|z\|^2`.
Parameters without any effect on the torque (a planar arm's inertias about
axes it never turns about) may change by :math:`w` at no torque at all.
Every such solution reproduces the identified torque exactly, on every motion.

**Physical consistency.** A body's ten parameters are physically realisable
iff its pseudo-inertia

.. math::

    J = \begin{bmatrix} \tfrac12\mathrm{tr}(I)\,\mathbf 1 - I & mc \\ (mc)^T & m \end{bmatrix} \succ 0

(Wensing, Kim and Slotine, 2017), which includes :math:`m > 0` and the
triangle inequalities; friction levels must be :math:`\ge 0`. The least-norm
vector can break this (a base parameter moved by a large amount is spread
over bodies that cannot absorb it). Then the null-space term is chosen to
restore it with the smallest change: SLSQP on
:math:`\tfrac12(\|z\|^2 + \bar D^2\|w\|^2)` (:math:`\bar D` the mean weight,
as if the parameters without effect made an average torque) subject to :math:`\lambda_{min}(J_k) \ge 10^{-3}\lambda_{min}(J_{k,nom})` for
every body whose nominal pseudo-inertia is positive definite and
:math:`f \ge 0` for every friction level estimated. Where no solution is
found (the base parameters themselves are not realisable, e.g. a negative
friction), the least-norm vector is kept and the violations are reported:
"physically consistent where possible".
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize

from rovo.models.urdf.inertia import INERTIAL_NAMES
from rovo.identification.base_parameters import stacked_regressor

__all__ = ["FullParameters", "full_parameters", "physical_violations", "pseudo_inertia"]

MARGIN = 1e-3  # a restored body keeps this share of its nominal smallest pseudo-inertia eigenvalue
#: A friction level this far below 0 is rounding (a level held at 0 by the fit, mapped through the base parameters),
#: not a violation; the returned vector has it at 0.
ROUNDOFF = 1e-12
_FRICTION = re.compile(r"(\.damping|\.coulomb|^coulomb\d+)$")


def pseudo_inertia(pi) -> np.ndarray:
    """The 4x4 pseudo-inertia of ten parameters ``[m, mcx, mcy, mcz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]``."""
    m, h = pi[0], np.asarray(pi[1:4])
    I = np.array([[pi[4], pi[5], pi[7]], [pi[5], pi[6], pi[8]], [pi[7], pi[8], pi[9]]])
    J = np.empty((4, 4))
    J[:3, :3] = 0.5 * np.trace(I) * np.eye(3) - I
    J[:3, 3] = J[3, :3] = h
    J[3, 3] = m
    return J


def _bodies(model) -> list[tuple[str, list[int]]]:
    """``(joint, indices of its ten inertial parameters)`` of every body named in ``param_names``."""
    names = list(model.param_names)
    out = []
    for joint in model.joint_names or ():
        keys = [f"{joint}.{p}" for p in INERTIAL_NAMES]
        if all(k in names for k in keys):
            out.append((joint, [names.index(k) for k in keys]))
    return out


def physical_violations(model, theta) -> list[str]:
    """What makes ``theta`` physically unrealisable: bodies with a pseudo-inertia not positive definite, negative friction."""
    theta = np.asarray(theta, dtype=float)
    out = []
    for joint, idx in _bodies(model):
        lam = float(np.linalg.eigvalsh(pseudo_inertia(theta[idx]))[0])
        if not lam > 0:
            out.append(f"body of {joint}: pseudo-inertia not positive definite (mass {theta[idx[0]]:.4g} kg, "
                       f"smallest eigenvalue {lam:.3g})")
    for k, name in enumerate(model.param_names):
        if _FRICTION.search(name) and theta[k] < -ROUNDOFF:
            out.append(f"{name} = {theta[k]:.4g} < 0")
    return out


@dataclass(frozen=True)
class FullParameters:
    """A full parameter vector for identified (base) parameters (module docstring).

    Attributes
    ----------
    theta : ndarray, shape (p,)
        The model's full ``theta``.
    projected : bool
        Whether the null-space term was used to restore physical consistency.
    violations : tuple of str
        What is still physically unrealisable (empty when consistent).
    change_norm : float
        :math:`\\|D\\delta\\|` (N·m), the torque-weighted change from the nominal values.
    """

    theta: np.ndarray
    projected: bool
    violations: tuple[str, ...]
    change_norm: float

    @property
    def consistent(self) -> bool:
        """Whether the vector is physically consistent."""
        return not self.violations


#: d J / d pi_k of :func:`pseudo_inertia` (linear in its ten parameters), shape (10, 4, 4).
_PSEUDO_BASIS = np.array([pseudo_inertia(e) for e in np.eye(10)])


def _consistency_constraint(model, nominal, friction: list[int], theta_of, T) -> dict | None:
    r"""SLSQP's inequality constraints of the projection (module docstring), as one vector with its exact Jacobian.

    For a body, :math:`g = \lambda_{min}(J(\pi(x))) - 10^{-3}\lambda_{min}(J_{nom})` with
    :math:`\partial\lambda_{min}/\partial\pi_k = v^T (\partial J/\partial\pi_k) v` (:math:`v` its unit
    eigenvector; :math:`J` is linear in :math:`\pi`) and :math:`\partial\pi/\partial x = T` rows, constant since
    :math:`\theta(x)` is affine; for a friction level :math:`g = \theta_k` with gradient :math:`T_k`.
    ``None`` if there is nothing to constrain.
    """
    bodies = []
    for _, idx in _bodies(model):
        floor = float(np.linalg.eigvalsh(pseudo_inertia(nominal[idx]))[0])
        if floor > 0:
            bodies.append((np.asarray(idx), MARGIN * floor))
    if not bodies and not friction:
        return None

    index = np.array([idx for idx, _ in bodies], dtype=int).reshape(len(bodies), 10)
    floors = np.array([f for _, f in bodies])
    T_bodies = T[index]  # (bodies, 10, x)

    def eigen(x):  # every body's pseudo-inertia at once: (bodies, 4, 4), its eigenvalues and vectors
        theta = theta_of(x)
        w, v = np.linalg.eigh(np.einsum("bk,kij->bij", theta[index], _PSEUDO_BASIS))
        return w[:, 0], v[:, :, 0], theta

    def fun(x):
        lowest, _, theta = eigen(x)
        return np.concatenate([lowest - floors, theta[friction] + ROUNDOFF])

    def jac(x):
        _, v, _ = eigen(x)
        grad = np.einsum("bi,kij,bj->bk", v, _PSEUDO_BASIS, v)  # d lambda_min / d pi, (bodies, 10)
        return np.vstack([np.einsum("bk,bkx->bx", grad, T_bodies), T[friction].reshape(len(friction), T.shape[1])])

    return {"type": "ineq", "fun": fun, "jac": jac}


def _snapped(theta: np.ndarray, friction: list[int]) -> np.ndarray:
    """``theta`` with the friction levels that are 0 up to :data:`ROUNDOFF` set to 0."""
    for k in friction:
        if -ROUNDOFF <= theta[k] < 0:
            theta[k] = 0.0
    return theta


#: The last projection: (weak reference to its result, the result's estimate as bytes, FullParameters).
_last: list = [None]


def full_parameters(result) -> FullParameters:
    """The full parameter vector closest to the model's that reproduces ``result``'s estimates (module docstring).

    Parameters
    ----------
    result : IdentificationResult
        An identification (:func:`rovo.identification.identify`).

    Returns
    -------
    FullParameters
        The same object for the same result and estimate (``rovo identify``
        checks consistency, then writes model.json: one projection).
    """
    import weakref

    estimate = np.asarray(result.estimate, dtype=float).tobytes()
    last = _last[0]
    if last is not None and last[0]() is result and last[1] == estimate:
        return last[2]
    full = _project(result)
    try:
        _last[0] = (weakref.ref(result), estimate, full)
    except TypeError:  # a stand-in for a result that cannot be referred to weakly: not kept
        _last[0] = None
    return full


def _project(result) -> FullParameters:
    """:func:`full_parameters` computed."""
    model = result._model
    names = list(model.param_names)
    nominal = np.asarray(model.theta, dtype=float)
    sel = [names.index(p) for p in result.params]
    base = result.base
    if base.full_rank:
        theta = result.theta()
        return FullParameters(theta, False, tuple(physical_violations(model, theta)),
                              float(np.linalg.norm(theta - nominal)))
    r, p = base.rank, len(sel)
    P = np.zeros((r, p))
    P[:, list(base.independent)] = np.eye(r)
    if base.dependent:
        P[:, list(base.dependent)] = base.K
    W = stacked_regressor(model, max(100, 4 * p), seed=0)[:, sel]
    D = np.sqrt(np.mean(W**2, axis=0))
    live = np.nonzero(D > 1e-12 * np.max(D))[0]
    dead = np.asarray(sel)[np.setdiff1d(np.arange(p), live)]
    A = P[:, live] / D[live]
    b = np.asarray(result.estimate, dtype=float) - P @ nominal[sel]
    u0 = np.linalg.lstsq(A, b, rcond=None)[0]
    N = scipy.linalg.null_space(A)
    m, weight = N.shape[1], float(np.mean(D[live]))

    def theta_of(x) -> np.ndarray:
        theta = nominal.copy()
        theta[np.asarray(sel)[live]] += (u0 + N @ x[:m]) / D[live]
        theta[dead] += x[m:]
        return theta

    start = np.zeros(m + dead.size)
    friction = [k for k in sel if _FRICTION.search(names[k])]
    theta = _snapped(theta_of(start), friction)
    violations = physical_violations(model, theta)
    if not violations or start.size == 0:
        return FullParameters(theta, False, tuple(violations), float(np.linalg.norm(u0)))
    T = np.zeros((nominal.size, start.size))  # d theta / d x, constant: theta_of is affine
    T[np.asarray(sel)[live], :m] = N / D[live][:, None]
    T[dead, m:] = np.eye(dead.size)
    constraint = _consistency_constraint(model, nominal, friction, theta_of, T)
    cost = np.concatenate([np.ones(m), np.full(dead.size, weight**2)])
    solution = scipy.optimize.minimize(lambda x: 0.5 * np.sum(cost * x**2), start, jac=lambda x: cost * x,
                                       method="SLSQP", constraints=[constraint] if constraint else [],
                                       options={"maxiter": 500, "ftol": 1e-12})
    restored = _snapped(theta_of(solution.x), friction)
    remaining = physical_violations(model, restored)
    if len(remaining) < len(violations):
        change = np.sqrt(np.sum(u0**2) + np.sum(cost * solution.x**2))
        return FullParameters(restored, True, tuple(remaining), float(change))
    return FullParameters(theta, False, tuple(violations), float(np.linalg.norm(u0)))
