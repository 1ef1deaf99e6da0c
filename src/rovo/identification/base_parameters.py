r"""Base (identifiable) parameters of a linear parameterisation, by QR decomposition.

The torque of a rigid arm is linear in its parameters (Property 5, (2.14)),
:math:`\tau = Y(q, \dot q, \ddot q)\theta`, but not every parameter changes
the torque: the first link of an arm whose first axis is vertical has no
gravity torque, so its mass is invisible; the inertias of consecutive links
about parallel axes enter only in sums. The columns of :math:`Y` are then
linearly dependent *for every motion*, and only combinations of the
parameters — the **base parameters** (Gautier & Khalil, 1990) — can be
identified from any data.

They are found numerically, the way Gautier does it: stack the regressor at
``samples`` random states,

.. math::

    W = \begin{bmatrix} Y(q_1, \dot q_1, \ddot q_1) \\ \vdots \\ Y(q_M, \dot q_M, \ddot q_M)\end{bmatrix}
    \in \mathbb{R}^{Mn \times p},

(positions uniform within the joint limits and within :math:`[-\pi, \pi]`,
velocities uniform in :math:`\pm 1` rad/s, accelerations in
:math:`\pm 5` rad/s²), scale each column to unit norm, and take the QR
decomposition with column pivoting :math:`WD^{-1}\Pi = QR` (:math:`D` the column norms). The numerical rank
:math:`r` is the number of diagonal entries :math:`|R_{kk}| > 10^{-8}|R_{11}|`;
the first :math:`r` pivoted columns are the independent ones
:math:`W_I`, the others :math:`W_D` satisfy :math:`W_D = W_I K` with
:math:`K = D_I^{-1} R_{11}^{-1}R_{12}D_D`, so

.. math::

    Y\theta = Y_I\theta_I + Y_D\theta_D = Y_I(\theta_I + K\theta_D) = Y_I\,\theta_B ,

and :math:`\theta_B = \theta_I + K\theta_D` are the base parameters: each is
an independent parameter plus a fixed combination of dependent ones. A
column of zero norm is a parameter with no effect at all; it belongs to no
base parameter. Random states make the result hold for all motions with
probability one; the relation :math:`W_D = W_I K` is checked on a second,
independent random sample.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

__all__ = ["BaseParameters", "base_parameters", "random_states", "stacked_regressor"]

RANK_TOL = 1e-8


def random_states(model, samples: int, seed: int = 0):
    r"""Random ``(q, v, a)``, each ``(samples, n)``: q within the limits and :math:`[-\pi, \pi]`, v in ±1, a in ±5."""
    n = model.n_dof
    rng = np.random.default_rng(seed)
    lo = np.maximum(model.q_min, -np.pi)
    hi = np.minimum(model.q_max, np.pi)
    q = rng.uniform(lo, hi, size=(samples, n))
    v = rng.uniform(-1.0, 1.0, size=(samples, n))
    a = rng.uniform(-5.0, 5.0, size=(samples, n))
    return q, v, a


def stacked_regressor(model, samples: int, seed: int = 0) -> np.ndarray:
    """The model's full regressor at ``samples`` random states, stacked: ``(samples * n, p)``."""
    q, v, a = random_states(model, samples, seed)
    Y = model.regressor(q, v, a)
    return Y.reshape(-1, Y.shape[-1])


@dataclass(frozen=True)
class BaseParameters:
    r"""The base parameters of a set of a model's parameters (module docstring).

    Attributes
    ----------
    names : tuple of str
        The parameters analysed, in the model's naming.
    independent : tuple of int
        Indices into ``names`` of the base columns :math:`I`, in increasing order.
    dependent : tuple of int
        Indices of the columns :math:`D` expressed through the base columns.
    no_effect : tuple of int
        Indices of parameters whose column is zero (they never change the
        torque); part of ``dependent`` with a zero column of :math:`K`.
    K : ndarray, shape (r, d)
        :math:`\theta_B = \theta_I + K\theta_D`.
    """

    names: tuple[str, ...]
    independent: tuple[int, ...]
    dependent: tuple[int, ...]
    no_effect: tuple[int, ...]
    K: np.ndarray

    @property
    def rank(self) -> int:
        """Number of base parameters :math:`r`."""
        return len(self.independent)

    @property
    def full_rank(self) -> bool:
        """Whether every parameter is identifiable on its own (no combination needed)."""
        return not self.dependent

    def values(self, theta_selected) -> np.ndarray:
        r""":math:`\theta_B = \theta_I + K\theta_D` from values of ``names`` (shape ``(..., len(names))``)."""
        th = np.asarray(theta_selected, dtype=float)
        base = th[..., list(self.independent)]
        if self.dependent:
            base = base + th[..., list(self.dependent)] @ self.K.T
        return base

    def columns(self, Y_selected) -> np.ndarray:
        """The base columns :math:`Y_I` of a regressor restricted to ``names``."""
        return np.asarray(Y_selected)[..., list(self.independent)]

    def labels(self, digits: int = 4) -> list[str]:
        """One readable label per base parameter, e.g. ``"a1 + 0.37*a9"``."""
        out = []
        for i, k in enumerate(self.independent):
            terms = [self.names[k]]
            for j, d in enumerate(self.dependent):
                c = float(self.K[i, j]) if self.K.size else 0.0
                if c == 0.0:
                    continue
                sign = "-" if c < 0 else "+"
                mag = abs(c)
                coef = "" if abs(mag - 1.0) < 10 ** (-digits) else f"{mag:.{digits}g}*"
                terms.append(f"{sign} {coef}{self.names[d]}")
            out.append(" ".join(terms))
        return out

    def combinations(self) -> list[dict]:
        """Each base parameter as ``{"label", "terms": {name: coefficient}}`` (JSON-friendly)."""
        out = []
        for i, (k, label) in enumerate(zip(self.independent, self.labels())):
            terms = {self.names[k]: 1.0}
            for j, d in enumerate(self.dependent):
                if self.K.size and self.K[i, j] != 0.0:
                    terms[self.names[d]] = float(self.K[i, j])
            out.append({"label": label, "terms": terms})
        return out


def base_parameters(model, names, *, samples: int | None = None, seed: int = 0, tol: float = RANK_TOL) -> BaseParameters:
    """Base parameters of the parameters ``names`` of ``model`` (the others held fixed).

    Parameters
    ----------
    model : ArmModel
        A parameterised model (``has_regressor``).
    names : sequence of str
        The parameters to analyse (a subset of ``model.param_names``).
    samples : int, optional
        Random states stacked (default ``max(100, 4 * len(names))``).
    seed : int
        Seed of the random states (a second seed checks the result).
    tol : float
        Relative rank tolerance on the diagonal of R.

    Returns
    -------
    BaseParameters

    Raises
    ------
    ValueError
        If a name is not a parameter of the model, or the dependence found on
        the first sample does not hold on a second one (increase ``samples``).
    """
    all_names = tuple(model.param_names)
    missing = [x for x in names if x not in all_names]
    if missing:
        raise ValueError(f"names: {missing} are not parameters of {model.name!r}")
    cols = [all_names.index(x) for x in names]
    p = len(cols)
    samples = max(100, 4 * p) if samples is None else int(samples)
    W = stacked_regressor(model, samples, seed)[:, cols]
    norms = np.linalg.norm(W, axis=0)
    scale = float(np.max(norms)) if p else 0.0
    zero = [k for k in range(p) if not norms[k] > 1e-12 * max(scale, 1e-300)]
    live = [k for k in range(p) if k not in zero]
    if not live:
        return BaseParameters(tuple(names), (), tuple(zero), tuple(zero), np.zeros((0, len(zero))))
    D = norms[live]
    Wn = W[:, live] / D
    _, R, piv = scipy.linalg.qr(Wn, mode="economic", pivoting=True)
    diag = np.abs(np.diag(R))
    r = int(np.sum(diag > tol * diag[0]))
    ind_local, dep_local = list(piv[:r]), list(piv[r:])
    independent = [live[k] for k in ind_local]
    dependent = [live[k] for k in dep_local]
    if dep_local:
        K_n = scipy.linalg.solve_triangular(R[:r, :r], R[:r, r:])
        K = K_n * D[dep_local][None, :] / D[ind_local][:, None]
        K[np.abs(K) < 1e-10 * max(1.0, float(np.max(np.abs(K))))] = 0.0
    else:
        K = np.zeros((r, 0))
    # check W_D = W_I K on an independent sample
    if dependent:
        W2 = stacked_regressor(model, samples, seed + 1)[:, cols]
        err = np.linalg.norm(W2[:, dependent] - W2[:, independent] @ K)
        ref = np.linalg.norm(W2[:, dependent]) + 1e-300
        if err > 1e-6 * ref:
            raise ValueError(
                f"the dependence of {[names[d] for d in dependent]} found on {samples} random states does not hold "
                f"on a second sample (relative error {err / ref:.2g}); increase samples"
            )
    # present the base parameters in the model's order, each with its dependents in the model's order
    order_i, order_d = np.argsort(independent), np.argsort(dependent)
    independent = [independent[k] for k in order_i]
    dependent = [dependent[k] for k in order_d]
    K = K[np.ix_(order_i, order_d)] if dependent else K[order_i]
    dependent_all = dependent + zero
    K_all = np.concatenate([K, np.zeros((r, len(zero)))], axis=1)
    return BaseParameters(tuple(names), tuple(independent), tuple(dependent_all), tuple(zero), K_all)
