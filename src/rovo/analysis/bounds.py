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

from .._checks import finite_array, positive_gain
from ..models.base import ArmModel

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
    value = np.maximum(final, start_best)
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


__all__ = [
    "DEFAULT_POINTS_PER_JOINT",
    "ModelBounds",
    "coriolis_bound",
    "coriolis_extremum",
    "friction_bound",
    "inertia_bounds",
    "model_bounds",
    "sigma_bound",
    "workspace_samples",
]
