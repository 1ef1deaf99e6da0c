r"""A model's stability analysis: workspace bounds and one theorem of :mod:`~rovo.analysis.stability`.

The study runs in named steps, each usable on its own:

1. :func:`check_inputs` — the theorem number, gains, velocity bound, Γ and β
   checked against the model and the theorem's needs (:data:`~rovo.analysis.stability.NEEDS`);
   messages name the inputs as the caller does (``labels``, e.g. command-line options);
2. :func:`evaluate` — the workspace constants of the model (:mod:`rovo.analysis.bounds`;
   Cartesian ones for Theorem 6), the theorem evaluated with them, and the notes
   the user should read with the result;
3. :func:`rovo.studies.region.with_empirical` — the region of attraction of
   the same loop measured by simulation (Theorems 1–5), so that the
   guaranteed and the true radius can be compared
   (:attr:`StabilityResult.conservatism`): a simulation study, so it lives
   with the studies; :func:`rovo.studies.region.analyse` chains the three.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from rovo._util.checks import finite_array, positive_gain, positive_scalar
from rovo.models.base import ArmModel
from rovo._util.strict_json import finite
from rovo.analysis.bounds import (DEFAULT_MIN_DET_RATIO, CartesianBounds, ModelBounds, cartesian_bounds, model_bounds, sigma_bound,
                     workspace_samples)
from rovo.analysis.stability import (ADAPTIVE_THEOREMS, DEFAULT_BETA, DEFAULT_GAMMA, JOINT_SPACE_THEOREMS, NEEDS, THEOREMS,
                                     TheoremBound, theorem1, theorem2, theorem3, theorem4, theorem5, theorem6)

#: Theorems whose loop has no controller gains (the observer alone).
OBSERVER_ONLY = (1, 4)


@dataclass(frozen=True)
class StabilityInputs:
    """The checked inputs of one theorem (:func:`check_inputs`).

    Gains are per-joint arrays; ``Kp``, ``Kd`` are ``None`` for the observer-only
    Theorems 1 and 4, ``gamma`` is ``None`` but for the adaptive Theorems 4 and 5.
    """

    theorem: int
    K: np.ndarray
    Kp: np.ndarray | None
    Kd: np.ndarray | None
    vmax: float | None
    gamma: np.ndarray | None
    beta: float


def _gain(value, name: str, n: int) -> np.ndarray:
    g = finite_array(value, name)
    if g.size == 1:  # one value for every joint
        g = g.reshape(())
    g = positive_gain(g, name, n)
    if g.ndim != 1:
        raise ValueError(f"{name} must be a scalar or {n} values (one per joint), got shape {g.shape}")
    return g


def _needs(theorem: int, missing: list[str], name) -> str:
    bound = {1: "m_v, the bound on |qdot|", 4: "m_v, the bound on |qdot|", 6: "m_d, the bound on |xdot_v|"}
    what = {"Kp": name("Kp"), "Kd": name("Kd"), "vmax": f"{name('vmax')} ({bound.get(theorem, 'm_d, the bound on |qdot_d|')})"}
    return f"theorem {theorem} needs " + " and ".join(what[m] for m in missing)


def check_inputs(
    arm: ArmModel,
    theorem: int,
    K,
    Kp=None,
    Kd=None,
    *,
    vmax: float | None = None,
    gamma=None,
    beta: float = DEFAULT_BETA,
    unequal_kd: str = "diagonal",
    empirical: bool = False,
    labels: dict[str, str] | None = None,
) -> StabilityInputs:
    """Check the inputs of Theorem ``theorem`` for ``arm`` (parameters as in :func:`analyse`).

    Every input that is given is checked, also one the theorem does not use
    (``Kp``, ``Kd`` of Theorems 1 and 4, ``gamma`` of Theorems 1–3 and 6).

    Parameters
    ----------
    labels : dict, optional
        How messages name the inputs (keys ``theorem``, ``K``, ``Kp``, ``Kd``,
        ``vmax``, ``gamma``, ``beta``, ``empirical``), e.g. the command-line
        options; default the names here.

    Raises
    ------
    ValueError
        Naming the input that is missing or wrong.
    """
    def name(key: str) -> str:
        return (labels or {}).get(key, key)

    if theorem not in THEOREMS:
        raise ValueError(f"{name('theorem')} must be one of {', '.join(map(str, THEOREMS))}, got {theorem!r}")
    missing = [key for key in NEEDS[theorem] if {"Kp": Kp, "Kd": Kd, "vmax": vmax}[key] is None]
    if missing:
        raise ValueError(_needs(theorem, missing, name))
    if theorem == 6 and not arm.has_kinematics:
        raise ValueError(
            f"theorem 6 needs Cartesian bounds, and model {arm.name!r} has no kinematics (jacobian, jacobian_dot); "
            "use e.g. puma560-3dof-planar, or call rovo.analysis.stability.theorem6() with the bounds"
        )
    if unequal_kd not in ("diagonal", "error"):
        raise ValueError(f"unequal_kd must be 'diagonal' or 'error', got {unequal_kd!r}")
    if empirical and theorem not in JOINT_SPACE_THEOREMS:
        raise ValueError(f"{name('empirical')} is implemented for theorems 1-5 only "
                         "(rovo.studies.region does not simulate the force loop of theorem 6)")
    n = arm.n_dof
    K = _gain(K, name("K"), n)
    Kp = None if Kp is None else _gain(Kp, name("Kp"), n)
    Kd = None if Kd is None else _gain(Kd, name("Kd"), n)
    beta = positive_scalar(beta, name("beta"))
    if vmax is not None:
        vmax = float(finite_array(vmax, name("vmax"), shape=()))
        if vmax < 0:
            raise ValueError(f"{name('vmax')} must be finite and >= 0, got {vmax}")
    if gamma is not None or theorem in ADAPTIVE_THEOREMS:
        gamma = np.atleast_1d(finite_array(DEFAULT_GAMMA if gamma is None else gamma, name("gamma")))
        if gamma.ndim != 1 or np.any(gamma <= 0):
            raise ValueError(f"{name('gamma')} must be positive (a scalar or the diagonal of Gamma), got {gamma.tolist()}")
        unknown = arm.unknown if arm.has_regressor else ()
        if unknown and gamma.size not in (1, len(unknown)):
            count = "1 value" if len(unknown) == 1 else f"1 or {len(unknown)} values"
            raise ValueError(f"{name('gamma')} must have {count} (one per unknown parameter of {arm.name!r}: "
                             f"{', '.join(unknown)}), got {gamma.size}")
    if theorem in OBSERVER_ONLY:
        Kp = Kd = None
    if Kd is not None and unequal_kd == "error" and not np.all(Kd == Kd[0]):
        raise ValueError(f"the theorems need {name('Kd')} = k_d I (equal entries), got {Kd.tolist()}")
    return StabilityInputs(int(theorem), K, Kp, Kd, vmax, gamma if theorem in ADAPTIVE_THEOREMS else None, beta)


# -- the result ---------------------------------------------------------------------------


@dataclass(frozen=True)
class StabilityResult:
    """A theorem evaluated for a model and gains, with the empirical region if it was measured.

    ``to_json()`` gives the fields the CLI prints: ``m_l``, ``m_u``, ``m_c``,
    ``m_f``, ``sigma``, ``p_l``, ``p_u``, ``condition_holds``, ``radius``,
    ``margin``, ``empirical_radius``, ``conservatism`` and the inputs.
    """

    model: str
    theorem: int
    K: tuple[float, ...]
    Kp: tuple[float, ...] | None
    Kd: tuple[float, ...] | None
    gamma: tuple[float, ...] | None
    vmax: float | None
    beta: float
    bounds: ModelBounds
    sigma: float
    result: TheoremBound
    empirical: object | None = None
    """The simulated region (:class:`rovo.studies.region.EmpiricalRegion`), if it was measured."""
    cartesian: CartesianBounds | None = None
    """Theorem 6's Cartesian bounds (then ``bounds`` holds their H_x, Property-7, F_x values)."""

    @property
    def condition_holds(self) -> bool:
        return self.result.condition_holds

    @property
    def radius(self) -> float:
        return self.result.radius

    @property
    def empirical_radius(self) -> float | None:
        return None if self.empirical is None else self.empirical.radius

    @property
    def kd_scalar(self) -> bool | None:
        return None if self.Kd is None else len(set(self.Kd)) == 1

    @property
    def conservatism(self) -> float | None:
        """``empirical_radius / radius`` (how many times the true region exceeds the guaranteed one)."""
        if self.empirical is None or not (0 < self.radius < math.inf):
            return None
        return self.empirical.radius / self.radius

    def to_json(self) -> dict:
        b = self.bounds
        out = {
            "model": self.model,
            "theorem": self.theorem,
            "K": list(self.K),
            "Kp": None if self.Kp is None else list(self.Kp),
            "Kd": None if self.Kd is None else list(self.Kd),
            "kd_scalar": self.kd_scalar,
            "gamma": None if self.gamma is None else list(self.gamma),
            "vmax": self.vmax,
            "beta": self.beta,
            "m_l": b.m_l,
            "m_u": b.m_u,
            "m_c": b.m_c,
            "m_f": b.m_f,
            "sigma": self.sigma,
            "p_l": self.result.p_l,
            "p_u": self.result.p_u,
            "n_samples": b.n_samples,
            "condition_holds": self.result.condition_holds,
            "sigma_required": self.result.sigma_required,
            "margin": self.result.margin,
            "radius": self.result.radius,
            "global_region": self.result.radius == math.inf,
            "constants": self.result.constants,
            "notes": list(self.result.notes),
        }
        if self.cartesian is not None:
            out["cartesian"] = dict(self.cartesian.__dict__)
        if self.empirical is not None:
            out["empirical_radius"] = self.empirical.radius
            out["conservatism"] = self.conservatism
            out["empirical"] = self.empirical.to_json()
        return finite(out)  # JSON has no inf/NaN


# -- evaluation ------------------------------------------------------------------------------


def _workspace_bounds(arm, inputs: StabilityInputs, q, min_det_ratio):
    """``(bounds, sigma, cartesian)``: the constants over the workspace (Cartesian for Theorem 6, else ``None``)."""
    if inputs.theorem == 6:
        cart = cartesian_bounds(arm, inputs.K, q, min_det_ratio=min_det_ratio)
        return cart.model_bounds(), cart.sigma, cart
    n = arm.n_dof
    qs = workspace_samples(n) if q is None else finite_array(q, "q", last_dim=n).reshape(-1, n)
    return model_bounds(arm, qs), sigma_bound(arm, inputs.K, qs), None


def _lyapunov_bounds(bounds: ModelBounds, inputs: StabilityInputs) -> tuple[float, float]:
    r"""Eigenvalue bounds :math:`p_l, p_u` of the theorem's :math:`P`, a block diagonal of H, :math:`K_p`, :math:`\Gamma^{-1}`."""
    p_l, p_u = bounds.m_l, bounds.m_u
    if inputs.Kp is not None:
        p_l, p_u = min(p_l, float(inputs.Kp.min())), max(p_u, float(inputs.Kp.max()))
    if inputs.gamma is not None:
        p_l, p_u = min(p_l, 1.0 / float(inputs.gamma.max())), max(p_u, 1.0 / float(inputs.gamma.min()))
    return p_l, p_u


def _theorem(inputs: StabilityInputs, bounds: ModelBounds, sigma: float, cart, constants: str) -> TheoremBound:
    """The theorem evaluated with the workspace constants."""
    common = dict(sigma=sigma, m_f=bounds.m_f, m_c=bounds.m_c)
    p_l, p_u = _lyapunov_bounds(bounds, inputs)
    th, vmax, kd, beta = inputs.theorem, inputs.vmax, inputs.Kd, inputs.beta
    if th == 1:
        return theorem1(**common, m_l=bounds.m_l, m_u=bounds.m_u, m_v=vmax, beta=beta)
    if th == 2:
        return theorem2(**common, p_l=p_l, p_u=p_u, kd=kd, beta=beta)
    if th == 3:
        return theorem3(**common, p_l=p_l, p_u=p_u, kd=kd, m_d=vmax, beta=beta)
    if th == 4:
        return theorem4(**common, p_l=p_l, p_u=p_u, m_v=vmax, beta=beta)
    if th == 5:
        return theorem5(**common, m_u=bounds.m_u, p_l=p_l, p_u=p_u, kd=kd, m_d=vmax, beta=beta, constants=constants)
    return theorem6(**common, p_l=p_l, p_u=p_u, kb=kd, m_x=cart.m_xd * vmax, m_d=vmax)


def _notes(inputs: StabilityInputs, bounds: ModelBounds, sigma: float, cart, res: TheoremBound) -> list[str]:
    """What the user should know about this evaluation besides the theorem's own notes."""
    th, Kd = inputs.theorem, inputs.Kd
    notes = []
    if Kd is not None and not np.all(Kd == Kd[0]):
        notes.append(
            f"{'B (Kd)' if th == 6 else 'Kd'} = {Kd.tolist()} is not k_d*I as Theorem {th} assumes; the condition and radius use its "
            "generalisation to a diagonal Kd (rovo.analysis.stability docstring), which reduces to the printed "
            "formula for equal gains"
        )
    if cart is not None:
        notes.append(
            f"Theorem 6 bounds are Cartesian (m_l, m_u of H_x, m_c of Property 7, m_f of F_x) over {cart.n_samples} "
            f"samples with |det J| >= {cart.min_det_ratio:g} max|det J| (away from singularities); Kp = G, Kd = B "
            f"of (5.6), vmax = m_d >= |xdot_v|, m_x = {res.constants['m_x']:.4g}; Theorem 6 has no beta"
        )
    if bounds.m_c == 0 and res.condition_holds:
        notes.append("m_c = 0 (no Coriolis terms): the region of attraction is the whole space")
    if not res.condition_holds:
        notes.append(
            f"the gain condition of Theorem {th} fails (sigma = {sigma:.4g} must exceed {res.sigma_required:.4g}): "
            "the theorem guarantees nothing for these gains"
        )
    return notes


def _floats(a) -> tuple[float, ...] | None:
    return None if a is None else tuple(float(x) for x in a)


def evaluate(
    arm: ArmModel,
    inputs: StabilityInputs,
    *,
    q=None,
    constants: str = "derived",
    min_det_ratio: float = DEFAULT_MIN_DET_RATIO,
) -> StabilityResult:
    """The theorem of ``inputs`` for ``arm``: workspace constants, condition, radius and notes (no simulation).

    ``q``, ``constants`` and ``min_det_ratio`` as in :func:`analyse`.
    """
    bounds, sigma, cart = _workspace_bounds(arm, inputs, q, min_det_ratio)
    res = _theorem(inputs, bounds, sigma, cart, constants)
    res = replace(res, notes=res.notes + tuple(_notes(inputs, bounds, sigma, cart, res)))
    return StabilityResult(arm.name, inputs.theorem, _floats(inputs.K), _floats(inputs.Kp), _floats(inputs.Kd),
                           _floats(inputs.gamma), inputs.vmax, inputs.beta, bounds, sigma, res, None, cart)


__all__ = ["OBSERVER_ONLY", "StabilityInputs", "StabilityResult", "check_inputs", "evaluate"]
