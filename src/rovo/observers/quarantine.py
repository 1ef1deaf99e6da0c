"""An estimator whose runaway runs are held finite, so that the rest of a batch goes on.

Monte-Carlo studies (the empirical region of attraction,
:mod:`rovo.studies.region`) simulate a batch of initial errors at once; a
run that diverges must neither stop the batch nor poison it with NaNs.
:class:`Quarantined` wraps any estimator of the contract: after each step it
asks the study's ``guard`` to mark the runs whose estimate is non-finite or
beyond the guard's cap, keeps their previous state and reports a zero
velocity for them. The guard remembers every run it has marked; the study
discards those runs.
"""

from __future__ import annotations

import numpy as np

from rovo.observers.base import Estimate, Estimator, estimator


def _rows(mask: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``mask`` of shape ``(B,)`` shaped to broadcast against ``x`` of shape ``(B, ...)``."""
    return mask.reshape(mask.shape + (1,) * (np.ndim(x) - 1))


@estimator
class Quarantined(Estimator):
    """``inner`` with its runaway runs quarantined (module docstring).

    Parameters
    ----------
    inner : Estimator
        The estimator of the study, batched over runs ``(B, n)``.
    guard : object
        ``guard.mark(x, capped=True) -> (B,) bool``: marks the runs whose
        ``x`` is non-finite (or beyond its cap when ``capped``) and returns
        every run marked so far.
    """

    inner: Estimator
    guard: object

    @property
    def n_dof(self) -> int:
        return self.inner.n_dof

    def init(self, q0, v0=None):
        return self.inner.init(q0, v0)

    def initial_estimate(self, state, v0) -> Estimate:
        return self.inner.initial_estimate(state, v0)

    def check_dt(self, dt: float) -> None:
        self.inner.check_dt(dt)

    def step(self, state, q, tau_prev, dt: float, f_ext=None):
        new, estimate = self.inner.step(state, q, tau_prev, dt, **({} if f_ext is None else {"f_ext": f_ext}))
        bad = self.guard.mark(estimate.v_hat)
        for name, x in estimate._asdict().items():
            if name != "v_hat":
                bad = self.guard.mark(x, capped=False)
        held = type(new)(*(np.where(_rows(bad, x_new), x_old, x_new) for x_old, x_new in zip(state, new)))
        reported = estimate._replace(**{
            name: np.where(_rows(bad, x), 0.0 if name == "v_hat" else np.nan_to_num(x), x)
            for name, x in estimate._asdict().items()
        })
        return held, reported
