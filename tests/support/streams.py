"""Samples for the streaming estimators: jittered timestamps, and an estimator stepped over samples."""

from __future__ import annotations

import numpy as np


def jittered_times(n_steps: int, dt: float, *, jitter: float = 0.25, seed: int = 0) -> np.ndarray:
    """``n_steps + 1`` increasing timestamps from 0 with periods ``dt (1 + u)``, ``u`` uniform in ``[-jitter, jitter]``."""
    rng = np.random.default_rng(seed)
    return np.concatenate(([0.0], np.cumsum(dt * (1 + rng.uniform(-jitter, jitter, n_steps)))))


def run(est, q, t, v0=None, *, start=None):
    """Step the streaming estimator ``est`` over the samples ``q`` ``(N, ...)`` at times ``t`` (no torque).

    Returns ``(states, estimates)``, one per sample: the state ``start``
    (default ``est.init(q[0], v0)``) and ``est.initial_estimate(start, v0)``
    first, then those after each ``est.step``.
    """
    state = est.init(q[0], v0) if start is None else start
    states, estimates = [state], [est.initial_estimate(state, v0)]
    for i in range(1, len(t)):
        state, e = est.step(state, q[i], None, t[i] - t[i - 1])
        states.append(state)
        estimates.append(e)
    return states, estimates


def derivative_chain(est, q, t, chain, v0=None, *, start=None) -> np.ndarray:
    """``chain(state)`` at every sample ``(N, ..., m + 1)``: a differentiator's estimates of ``q`` and its derivatives.

    For estimators whose state is that chain (Levant's ``z``, the high-gain
    observer's ``x``); checks on the way that every estimate after the first
    is the chain's first derivative.
    """
    states, estimates = run(est, q, t, v0, start=start)
    for state, e in zip(states[1:], estimates[1:]):
        np.testing.assert_array_equal(e.v_hat, chain(state)[..., 1])
    return np.array([chain(state) for state in states])
