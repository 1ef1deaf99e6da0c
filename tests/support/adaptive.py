"""The adaptive observer on a log: a moving arm's log, and its streaming form run against its functional form."""

from __future__ import annotations

import numpy as np

from rovo.observers import AdaptiveObserver


def moving_log(model, n: int, dt: float, sigma: float, seed: int = 3):
    """A log of the arm moving on sines: its inverse-dynamics torques, and the positions with noise ``sigma`` (rad)."""
    t, w, phase = np.arange(n)[:, None] * dt, 1.0 + np.arange(model.n_dof), np.arange(model.n_dof)
    q = 0.5 * np.sin(w * t + phase)
    tau = model.inverse_dynamics(q, 0.5 * w * np.cos(w * t + phase), -w * w * q)
    return q + sigma * np.random.default_rng(seed).standard_normal(q.shape), tau


def stream_against_functional(model, K, gamma, q, tau, dts, *, bounds=None, a0=None, law="decorrelated",
                              discretisation="auto", v0=None) -> int:
    """Run ``AdaptiveObserver.update`` and ``AdaptiveObserver.step`` over a log and assert they agree to 1e-12.

    Also compares the streaming state and full estimate every 97 samples
    (reading them must not disturb the run). Returns the number of samples where â did not move
    at all: where no box holds it, the projection's rejections.
    """
    assert model.unknown_point_form is not None  # the float path is what this compares
    functional = AdaptiveObserver(model, K, gamma, law=law, discretisation=discretisation, bounds=bounds, a0=a0)
    obs = functional.stream(dts[0])
    obs.reset(q[0], v0)
    state = functional.init(q[0], None if v0 is None else np.asarray(v0, dtype=float))
    kept = 0
    for i in range(1, len(q)):
        v_stream = obs.update(q[i], tau[i - 1], dt=dts[i - 1])
        a_prev = state.a_hat
        state, est = functional.step(state, q[i], tau[i - 1], dts[i - 1])
        np.testing.assert_allclose(v_stream, est.v_hat, rtol=0, atol=1e-12)
        np.testing.assert_allclose(obs.a_hat, est.a_hat, rtol=0, atol=1e-12)
        kept += bool(np.array_equal(est.a_hat, a_prev))
        if i % 97 == 0:
            for mine, theirs in zip((*obs.state, *obs.estimate), (*state, *est)):
                np.testing.assert_allclose(mine, theirs, rtol=0, atol=1e-12)
    return kept
