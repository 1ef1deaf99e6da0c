r"""Workspace bounds of a model's dynamics: the constants of Properties 1–2 and σ.

The stability theorems of chapters 3–4 are stated in a handful of constants
that bound the dynamics uniformly over the workspace:

* :math:`m_l = \min_q \lambda_{\min}(H(q))`, :math:`m_u = \max_q
  \lambda_{\max}(H(q))` — Property 1 (for a symmetric positive definite
  :math:`H` these are the bounds of :math:`\|H(q)\|` and of
  :math:`\|H^{-1}(q)\|^{-1}`);
* :math:`m_c`, the smallest constant with :math:`\|C(q, x)\|_2 \le m_c\|x\|`
  for every :math:`q, x` — Property 2, (2.13). :math:`C` is linear in
  :math:`x`, so :math:`m_c = \max_q \max_{\|x\|=1} \|C(q, x)\|_2`;
* :math:`m_f = \lambda_{\min}(F)`;
* :math:`\underline\sigma = \min_q \lambda_{\min}(KH(q) + H(q)K)/2` for the
  observer gain :math:`K` (Theorems 1–5).

The workspace is sampled, by default on a grid of :math:`[-\pi, \pi]` per joint
(every rovo model has revolute joints, and the dynamics are :math:`2\pi`-periodic
in each angle, so this grid covers all configurations). The grid has
:math:`4k + 1` points per joint, so it contains :math:`0, \pm\pi/2, \pm\pi`.
For the planar two-joint family (2.2, 3.5.1, 4.4.1), :math:`H` is affine in
:math:`c_2` and :math:`C` is :math:`s_2` times a matrix linear in :math:`x`, so the
extremes of :math:`\lambda_{\min}` (concave in :math:`c_2`), :math:`\lambda_{\max}`
(convex) and :math:`|s_2|` sit at :math:`q_2 \in \{0, \pm\pi/2, \pm\pi\}` and the grid
bounds are exact. For other models a grid (or random sample) gives the bound
on the samples only; refine ``points_per_joint`` to check it has converged.

The inner maximum of :math:`m_c` over unit :math:`x` (the norm of a trilinear
form, no closed form in general) is found per sample by the higher-order power
method: from the best of a set of starting directions, alternate
:math:`(u, v) \leftarrow` top singular vectors of :math:`C(q, x)` and
:math:`x_k \leftarrow u^T C(q, e_k) v` normalised. Each step cannot decrease
:math:`u^TC(q,x)v`, and it converges to the maximum from a good start; the
starting set is dense on the circle for two joints.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rovo._util.checks import finite_array, positive_gain
from rovo.models.base import ArmModel

DEFAULT_POINTS_PER_JOINT = {1: 721, 2: 121, 3: 41}
"""Grid size per joint by number of joints (total 721, 14641, 68921 points); more joints use random samples."""

DEFAULT_RANDOM_SAMPLES = 20000


def workspace_samples(
    n_dof: int,
    *,
    ranges=None,
    points_per_joint: int | None = None,
    random: int | None = None,
    seed: int = 0,
) -> np.ndarray:
    r"""Joint configurations covering the workspace, shape ``(M, n)``.

    Parameters
    ----------
    n_dof : int
        Number of joints ``n``.
    ranges : array_like, shape (n, 2), optional
        ``[low, high]`` of each joint in rad; default :math:`[-\pi, \pi]` for
        every (revolute) joint.
    points_per_joint : int, optional
        Grid points per joint (end points included); default
        ``DEFAULT_POINTS_PER_JOINT[n]`` (``4k + 1`` points, so the default
        range contains 0, ±π/2, ±π).
    random : int, optional
        Draw this many uniform samples instead of a grid (the default for
        more than three joints, with ``DEFAULT_RANDOM_SAMPLES``).
    seed : int
        Seed of the random samples.
    """
    if ranges is None:
        ranges = np.tile([-np.pi, np.pi], (n_dof, 1))
    ranges = finite_array(ranges, "ranges", shape=(n_dof, 2))
    if np.any(ranges[:, 1] < ranges[:, 0]):
        raise ValueError(f"ranges must have low <= high on every joint, got {ranges.tolist()}")
    if random is None and points_per_joint is None and n_dof not in DEFAULT_POINTS_PER_JOINT:
        random = DEFAULT_RANDOM_SAMPLES
    if random is not None:
        if int(random) != random or random < 1:
            raise ValueError(f"random must be a positive integer, got {random!r}")
        u = np.random.default_rng(seed).random((int(random), n_dof))
        return ranges[:, 0] + u * (ranges[:, 1] - ranges[:, 0])
    k = DEFAULT_POINTS_PER_JOINT[n_dof] if points_per_joint is None else points_per_joint
    if int(k) != k or k < 1:
        raise ValueError(f"points_per_joint must be a positive integer, got {points_per_joint!r}")
    axes = [np.linspace(lo, hi, int(k)) for lo, hi in ranges]
    return np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, n_dof)


@dataclass(frozen=True)
class ModelBounds:
    """Workspace constants of a model (module docstring); inertias in kg·m², friction in N·m·s/rad.

    Attributes
    ----------
    m_l, m_u : float
        Smallest and largest eigenvalue of :math:`H(q)` over the samples (Property 1).
    m_c : float
        :math:`\\max_q \\max_{\\|x\\|=1}\\|C(q,x)\\|_2` over the samples (Property 2, (2.13)).
    m_f : float
        :math:`\\lambda_{\\min}(F)`.
    n_samples : int
        Number of configurations the bounds were taken over.
    """

    m_l: float
    m_u: float
    m_c: float
    m_f: float
    n_samples: int


def _starting_directions(n: int, seed: int = 0) -> np.ndarray:
    """Unit directions to start the power method from, ``(S, n)``; ±x give the same norm."""
    if n == 1:
        return np.ones((1, 1))
    if n == 2:
        angles = np.linspace(0.0, np.pi, 24, endpoint=False)
        return np.stack((np.cos(angles), np.sin(angles)), -1)
    rng = np.random.default_rng(seed)
    dirs = np.concatenate((np.eye(n), np.ones((1, n)), rng.standard_normal((8 * n, n))))
    return dirs / np.linalg.norm(dirs, axis=-1, keepdims=True)


def _trilinear_extremum(basis: np.ndarray, iterations: int = 40):
    r"""Per sample ``m``, :math:`\max_{\|x\|=1}\|\sum_k x_kA_{mk}\|_2` of ``basis`` ``(M, k, a, b)``: ``(value (M,), x (M, k))``.

    The higher-order power method from the best starting direction (module docstring).
    """
    n = basis.shape[1]
    starts = _starting_directions(n)
    norms = np.linalg.norm(np.einsum("sk,mkij->msij", starts, basis), ord=2, axis=(-2, -1))  # (M, S)
    x = starts[np.argmax(norms, axis=1)]  # (M, n)
    for _ in range(iterations):
        u, _, vh = np.linalg.svd(np.einsum("mk,mkij->mij", x, basis))
        grad = np.einsum("mi,mkij,mj->mk", u[:, :, 0], basis, vh[:, 0, :])
        size = np.linalg.norm(grad, axis=-1, keepdims=True)
        x = np.where(size > 0, grad / np.where(size > 0, size, 1.0), x)
    final = np.linalg.norm(np.einsum("mk,mkij->mij", x, basis), ord=2, axis=(-2, -1))
    # the power method never decreases the value, but keep the better of start and end to be safe
    start_best = norms.max(axis=1)
    x = np.where((final >= start_best)[:, None], x, starts[np.argmax(norms, axis=1)])
    return np.maximum(final, start_best), x


def coriolis_extremum(model: ArmModel, q: np.ndarray, *, iterations: int = 40):
    r"""Where :math:`\|C(q, x)\|_2` over ``q`` ``(M, n)`` and unit :math:`x` is largest: ``(m_c, q_star, x_star)``.

    Uses :math:`C(q, x) = \sum_k x_k C(q, e_k)` (linearity in :math:`x`) and the
    higher-order power method from the best starting direction (module
    docstring). For a model without Coriolis terms ``m_c = 0`` and
    ``q_star``, ``x_star`` are the first sample and the first axis.
    """
    q = np.asarray(q, dtype=float)
    n = model.n_dof
    eye = np.eye(n)
    basis = np.stack([model.C(q, np.broadcast_to(eye[k], q.shape)) for k in range(n)], 1)  # (M, k, n, n)
    if not np.any(basis):
        return 0.0, q[0].copy(), eye[0].copy()
    value, x = _trilinear_extremum(basis, iterations)
    i = int(np.argmax(value))
    return float(value[i]), q[i].copy(), x[i].copy()


def coriolis_bound(model: ArmModel, q: np.ndarray, *, iterations: int = 40) -> float:
    r""":math:`m_c = \max_q \max_{\|x\|=1}\|C(q, x)\|_2` over the configurations ``q`` ``(M, n)``."""
    return coriolis_extremum(model, q, iterations=iterations)[0]


def inertia_bounds(model: ArmModel, q: np.ndarray) -> tuple[float, float]:
    """``(m_l, m_u)``: extreme eigenvalues of :math:`H(q)` over the configurations ``q``."""
    eig = np.linalg.eigvalsh(model.H(np.asarray(q, dtype=float)))
    return float(eig[..., 0].min()), float(eig[..., -1].max())


def friction_bound(model: ArmModel) -> float:
    """:math:`m_f = \\lambda_{\\min}(F)` (of the symmetric part of ``F``)."""
    F = np.asarray(model.F, dtype=float)
    return float(np.linalg.eigvalsh((F + F.T) / 2.0)[0])


def model_bounds(model: ArmModel, q: np.ndarray | None = None) -> ModelBounds:
    """:class:`ModelBounds` of ``model`` over ``q`` (default :func:`workspace_samples`)."""
    q = workspace_samples(model.n_dof) if q is None else finite_array(q, "q", last_dim=model.n_dof).reshape(-1, model.n_dof)
    m_l, m_u = inertia_bounds(model, q)
    return ModelBounds(m_l, m_u, coriolis_bound(model, q), friction_bound(model), int(q.shape[0]))


def sigma_bound(model: ArmModel, K, q: np.ndarray | None = None) -> float:
    r""":math:`\underline\sigma = \min_q \lambda_{\min}(KH(q) + H(q)K)/2` for the diagonal gain ``K`` ``(n,)``.

    With :math:`K = kI` this is :math:`k\,m_l`.
    """
    n = model.n_dof
    K = positive_gain(K, "K", n)
    if K.ndim != 1:
        raise ValueError(f"K must have shape ({n},), got {K.shape}")
    q = workspace_samples(n) if q is None else finite_array(q, "q", last_dim=n).reshape(-1, n)
    H = model.H(q)
    S = K[:, None] * H + H * K[None, :]
    return float(np.linalg.eigvalsh(S)[..., 0].min() / 2.0)


# -- Cartesian bounds of Theorem 6 (chapter 5) ---------------------------------------------

DEFAULT_MIN_DET_RATIO = 0.3
r"""Default singularity margin of :func:`nonsingular_samples`: keep :math:`|\det J(q)| \ge 0.3\max_q|\det J(q)|`.

For the planar 3-DOF PUMA (:math:`\det J = a_1a_2\sin q_2`) this is
:math:`|\sin q_2| \ge 0.3` (:math:`q_2` at least 17.5° from 0 and π); the
chapter-5 ellipse, elbow up, has :math:`q_2 \in [1.51, 2.79]` rad,
:math:`|\sin q_2| \ge 0.34`, so it stays inside this workspace.
"""


def nonsingular_samples(model, q: np.ndarray | None = None, *, min_det_ratio: float = DEFAULT_MIN_DET_RATIO) -> np.ndarray:
    r"""The samples ``q`` (default :func:`workspace_samples`) away from kinematic singularities.

    Keeps :math:`|\det J(q)| \ge` ``min_det_ratio`` :math:`\cdot\max|\det J|` (the
    maximum over the same samples), for any model with a square ``jacobian``.
    The Cartesian bounds grow without limit at a singularity (:math:`J^{-1}`
    blows up), so Theorem 6 can only be stated on such a reduced workspace,
    and the bounds are set by the kept samples nearest the margin: on the
    default 41-per-joint grid (9° steps) the nearest kept :math:`q_2` is 18°
    (:math:`|\sin q_2| = 0.309`); a grid whose nearest kept :math:`q_2` is further
    in gives much smaller bounds (25 per joint, 15° steps, keeps 30° and gives
    :math:`m_u` = 207 instead of 554 kg), so check the grid against the margin.
    """
    if not model.has_kinematics:
        raise ValueError(f"model {model.name!r} has no jacobian/jacobian_dot (kinematics)")
    if not (0.0 < float(min_det_ratio) < 1.0):
        raise ValueError(f"min_det_ratio must be in (0, 1), got {min_det_ratio!r}")
    n = model.n_dof
    q = workspace_samples(n) if q is None else finite_array(q, "q", last_dim=n).reshape(-1, n)
    J = np.asarray(model.jacobian(q), dtype=float)
    if J.shape[-2:] != (n, n):
        raise ValueError(f"Theorem 6 needs a square Jacobian ({n} x {n}), got {J.shape[-2:]}")
    det = np.abs(np.linalg.det(J))
    keep = det >= float(min_det_ratio) * det.max()
    if det.max() <= 0 or not np.any(keep):
        raise ValueError("every sample is singular (det J = 0)")
    return q[keep]


@dataclass(frozen=True)
class CartesianBounds:
    r"""Workspace constants of Theorem 6 over non-singular samples (units of :math:`x`: m, m, rad mixed, as in the thesis).

    Attributes
    ----------
    m_l, m_u : float
        Extreme eigenvalues of :math:`H_x = J^{-T}HJ^{-1}` (Property 6).
    m_c : float
        Property 7: :math:`\max_q\max_{\|u\|=1}\|J^{-T}C(q, J^{-1}u)J^{-1}\|_2`.
    m_f : float
        :math:`\min_q\lambda_{\min}(F_x)`, :math:`F_x = J^{-T}FJ^{-1}`.
    sigma : float
        :math:`\min_q\lambda_{\min}(J^{-T}(KH + HK)J^{-1})/2` for the observer gain ``K``.
    m_jdot : float
        :math:`\max_q\max_{\|u\|=1}\|\dot J(q, J^{-1}u)\|_2` (the proof's bound of
        :math:`\|\tilde{\dot J}\|` per unit :math:`\|\dot{\tilde x}\|`).
    m_xd : float
        :math:`\max_q \|H_x\|\,\|J^{-1}\|\,\max_{\|u\|=1}\|\dot J(q, J^{-1}u)\|` (per sample,
        then maximised); Theorem 6's :math:`m_x` is ``m_xd`` times :math:`m_d`.
    j_inv_max : float
        :math:`\max_q\|J^{-1}(q)\|_2`.
    min_det_ratio : float
        The singularity margin the samples were filtered with.
    n_samples : int
    """

    m_l: float
    m_u: float
    m_c: float
    m_f: float
    sigma: float
    m_jdot: float
    m_xd: float
    j_inv_max: float
    min_det_ratio: float
    n_samples: int

    def model_bounds(self) -> ModelBounds:
        return ModelBounds(self.m_l, self.m_u, self.m_c, self.m_f, self.n_samples)


def cartesian_bounds(model, K, q: np.ndarray | None = None, *, min_det_ratio: float = DEFAULT_MIN_DET_RATIO,
                     iterations: int = 15) -> CartesianBounds:
    r""":class:`CartesianBounds` of Theorem 6 for ``model`` (with ``jacobian``, ``jacobian_dot``) and observer gain ``K``.

    ``q`` are candidate samples (default :func:`nonsingular_samples`'s grid), filtered by
    :func:`nonsingular_samples` with ``min_det_ratio``. Both trilinear norms
    (:math:`m_c` and the :math:`\dot J` bound) use the power method of
    :func:`coriolis_extremum` on the bases :math:`J^{-T}C(q, J^{-1}e_k)J^{-1}` and
    :math:`\dot J(q, J^{-1}e_k)` (both linear in the velocity); 15 iterations
    agree with 40 to machine precision on the planar 3-DOF PUMA.
    """
    n = model.n_dof
    K = positive_gain(K, "K", n)
    if K.ndim != 1:
        raise ValueError(f"K must have shape ({n},), got {K.shape}")
    q = nonsingular_samples(model, q, min_det_ratio=min_det_ratio)
    J = np.asarray(model.jacobian(q), dtype=float)
    Ji = np.linalg.inv(J)
    JiT = np.swapaxes(Ji, -1, -2)
    H = model.H(q)
    Hx = JiT @ H @ Ji
    eig = np.linalg.eigvalsh((Hx + np.swapaxes(Hx, -1, -2)) / 2)
    F = np.asarray(model.F, dtype=float)
    Fx = JiT @ ((F + F.T) / 2) @ Ji
    S = JiT @ (K[:, None] * H + H * K[None, :]) @ Ji
    sigma = float(np.linalg.eigvalsh((S + np.swapaxes(S, -1, -2)) / 2)[..., 0].min() / 2.0)
    m_f = float(np.linalg.eigvalsh(Fx)[..., 0].min())
    # velocities J^{-1} e_k, one per Cartesian axis k: (M, k, n)
    v = np.swapaxes(Ji, -1, -2)
    cbasis = np.stack([JiT @ model.C(q, v[:, k]) @ Ji for k in range(n)], 1)
    jbasis = np.stack([np.asarray(model.jacobian_dot(q, v[:, k]), dtype=float) for k in range(n)], 1)
    m_c = 0.0 if not np.any(cbasis) else float(_trilinear_extremum(cbasis, iterations)[0].max())
    jd = np.zeros(q.shape[0]) if not np.any(jbasis) else _trilinear_extremum(jbasis, iterations)[0]
    j_inv = np.linalg.norm(Ji, ord=2, axis=(-2, -1))
    m_xd = float(np.max(eig[..., -1] * j_inv * jd))
    return CartesianBounds(float(eig[..., 0].min()), float(eig[..., -1].max()), m_c, m_f, sigma, float(jd.max()),
                           m_xd, float(j_inv.max()), float(min_det_ratio), int(q.shape[0]))


__all__ = [
    "DEFAULT_MIN_DET_RATIO",
    "DEFAULT_POINTS_PER_JOINT",
    "CartesianBounds",
    "cartesian_bounds",
    "nonsingular_samples",
    "ModelBounds",
    "coriolis_bound",
    "coriolis_extremum",
    "friction_bound",
    "inertia_bounds",
    "model_bounds",
    "sigma_bound",
    "workspace_samples",
]
