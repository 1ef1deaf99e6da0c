"""The estimator contract, checked for every estimator in the registry.

Each registered estimator must: give the same estimate in its batched
functional form and its streaming form (to 1e-12 over 1,000 samples with
jittered periods); refuse bad input with a ``ValueError`` naming the
argument; estimate a real log to within a sane error of the truth; list its
parameters in ``rovo estimate --list-methods``; and be tunable by
:func:`rovo.tuning.tune_estimator`. A user's estimator (the example of
docs/estimators.md) registers and passes the same checks with nothing else touched.
"""

from __future__ import annotations


import numpy as np
import pytest
from typer.testing import CliRunner

import rovo
from rovo.cli import app
from rovo.studies.excitation import synthesize_logs
from rovo.logs import Log
from rovo.observers import REGISTRY, register
from rovo.observers.registry import get
from rovo.observers.whole_log import estimate_velocities
from rovo.tuning import tune_estimator
from support import ROOT

N_STEPS = 1000


@pytest.fixture(scope="module")
def model():
    """The PUMA 2-DOF with the payload parameterisation: every registered estimator runs on it."""
    return rovo.models.load("puma560-2dof-payload")


@pytest.fixture(scope="module")
def run(model):
    """A 250 Hz excitation log with 0.0818° noise and its true velocity, with jittered timestamps."""
    (syn,) = synthesize_logs(model, n_logs=1, duration=(N_STEPS + 1) * 0.004, seed=4)
    log = syn.log
    rng = np.random.default_rng(1)
    t = log.t + np.concatenate(([0.0], rng.uniform(-4e-4, 4e-4, len(log.t) - 1)))
    return Log(t, log.q, log.tau), syn.v


def typical(spec) -> dict:
    return {p.name: p.typical for p in spec.parameters}


def _functional_batch(estimator, q, tau, t, v0):
    """The functional form over a batch of 3 copies of the log (each shifted in position): estimates (3, N, n)."""
    offsets = np.array([0.0, 0.01, -0.02])[:, None]
    qb = q[None] + offsets[..., None]
    state = estimator.init(qb[:, 0], np.broadcast_to(v0, qb[:, 0].shape))
    out = [np.broadcast_to(v0, qb[:, 0].shape)]
    for i in range(1, q.shape[0]):
        state, est = estimator.step(state, qb[:, i], np.broadcast_to(tau[i - 1], qb[:, i].shape), t[i] - t[i - 1])
        out.append(np.asarray(est.v_hat))
    return np.stack(out, axis=1), qb


@pytest.mark.parametrize("name", list(REGISTRY))
def test_batched_functional_form_equals_streaming_form(name, model, run):
    spec = get(name)
    log, _ = run
    v0 = np.array([0.05, -0.02])
    functional = spec.build(model, **typical(spec))
    batch, qb = _functional_batch(functional, log.q, log.tau, log.t, v0)
    for b in range(3):
        stream = spec.stream(model, dt=0.004, **typical(spec))
        got = [stream.reset(qb[b, 0], v0)]
        for i in range(1, len(log.t)):
            got.append(stream.update(qb[b, i], log.tau[i - 1], dt=log.t[i] - log.t[i - 1]))
        np.testing.assert_allclose(np.array(got), batch[b], rtol=0, atol=1e-12)
    assert len(log.t) > N_STEPS


@pytest.mark.parametrize("name", list(REGISTRY))
def test_offline_estimate_is_the_streaming_loop_and_tracks_the_truth(name, model, run):
    spec = get(name)
    log, v_true = run
    v_hat = estimate_velocities(model, log, name, **typical(spec))
    stream = spec.stream(model, dt=0.004, **typical(spec))
    assert np.array_equal(v_hat[0], stream.reset(log.q[0]))
    for i in (1, 2, 3):
        np.testing.assert_array_equal(v_hat[i], stream.update(log.q[i], log.tau[i - 1], dt=log.t[i] - log.t[i - 1]))
    # with its typical parameters every estimator is a working one: no worse than the plain difference
    late = log.t > 1.0
    rms = np.sqrt(np.mean((v_hat[late] - v_true[late]) ** 2, axis=0))
    crude = np.sqrt(np.mean((estimate_velocities(model, log, "difference")[late] - v_true[late]) ** 2, axis=0))
    assert np.all(rms <= 1.1 * crude), (rms, crude)


@pytest.mark.parametrize("name", list(REGISTRY))
def test_the_initial_velocity_is_used_exactly_where_declared(name, model, run):
    """``accepts_v0``: the estimates after the first sample depend on ``v0`` if and only if the estimator says so."""
    spec = get(name)
    log, _ = run

    def updates(v0):
        stream = spec.stream(model, dt=0.004, **typical(spec))
        first = stream.reset(log.q[0], v0)
        return first, np.array([stream.update(log.q[i], log.tau[i - 1], dt=log.t[i] - log.t[i - 1]) for i in (1, 2, 3)])

    (first, moved), (_, still) = updates([0.5, -0.3]), updates([0.0, 0.0])
    np.testing.assert_array_equal(first, [0.5, -0.3])  # every estimator reports v0 at the first sample
    if spec.accepts_v0:
        assert np.max(np.abs(moved - still)) > 1e-6
    else:
        np.testing.assert_array_equal(moved, still)


@pytest.mark.parametrize("name", [n for n, s in REGISTRY.items() if s.parameter_estimate])
def test_a_declared_parameter_estimate_has_one_column_per_unknown_parameter(name, model, run):
    from rovo.observers.whole_log import estimate_log

    spec = get(name)
    log, _ = run
    extras = estimate_log(model, log, name, **typical(spec)).extras
    estimate = extras[spec.parameter_estimate]
    assert estimate.shape == (len(log.t), len(model.unknown))
    np.testing.assert_array_equal(estimate[0], 0.0)  # the default initial estimate
    assert np.ptp(estimate[:, 0]) > 0  # it adapts


BAD_UPDATES = [
    (dict(q="12"), "q must be"),
    (dict(q={0: 1.0, 1: 2.0}), "q must be"),
    (dict(q=[1.0]), "q must have 2 entries"),
    (dict(q=[1.0, np.nan]), "q must be finite"),
    (dict(q=[True, False]), "q must be a sequence of 2 real numbers"),
    (dict(q=[1 + 1j, 0.0]), "q must be a sequence of 2 real numbers"),
    (dict(q=np.zeros((2, 2))), "q must be a real array of shape"),
    (dict(tau_prev=[1.0, 2.0, 3.0]), "tau_prev must have 2 entries"),
    (dict(dt=True), "dt must be a number of seconds"),
    (dict(dt="0.004"), "dt must be a number of seconds"),
    (dict(dt=-0.004), "dt must be finite and > 0"),
    (dict(f_ext=[1.0, 0.0]), "f_ext"),
]


@pytest.mark.parametrize("name", list(REGISTRY))
@pytest.mark.parametrize("bad,words", BAD_UPDATES, ids=[w for _, w in BAD_UPDATES])
def test_bad_input_is_a_clear_error_and_keeps_the_state(name, bad, words, model):
    spec = get(name)
    stream = spec.stream(model, dt=0.004, **typical(spec))
    if words == "f_ext" and spec.accepts_f_ext:
        pytest.skip("takes a contact force (the model decides whether it can map it)")
    with pytest.raises(RuntimeError, match="reset"):
        stream.update([0.0, 0.0], [0.0, 0.0])
    stream.reset([0.1, 0.2])
    stream.update([0.1, 0.2], [1.0, 1.0])
    before = stream.state
    args = {"q": [0.1, 0.2], "tau_prev": [1.0, 1.0], **bad}
    with pytest.raises(ValueError, match=words):
        stream.update(args.pop("q"), args.pop("tau_prev"), **args)
    for old, new in zip(before, stream.state):
        np.testing.assert_array_equal(old, new)


@pytest.mark.parametrize("name", list(REGISTRY))
def test_parameters_are_declared_for_tuning_and_the_command_line(name):
    spec = get(name)
    for p in spec.parameters:
        assert isinstance(p.unit, str) and p.doc
        assert 0 < p.low < p.high if p.log_scale else p.low < p.high
        assert p.low <= p.typical <= p.high
    for o in spec.options:
        assert o.default in o.choices
    out = CliRunner().invoke(app, ["estimate", "--list-methods"])
    assert out.exit_code == 0
    assert name in out.output and all(k in out.output for k in spec.keywords())


@pytest.mark.parametrize("name", ["observer", "filtered-difference"])
def test_missing_and_unknown_keywords_name_the_parameter(name, model):
    spec = get(name)
    required = [p.name for p in spec.parameters if p.required]
    with pytest.raises(ValueError, match=f"needs {required[0]}"):
        spec.build(model)
    with pytest.raises(ValueError, match="does not use bogus"):
        spec.build(model, **typical(spec), bogus=1.0)


# -- a user's estimator, exactly as in the docs ------------------------------------------


def readme_example() -> str:
    """The code block of docs/estimators.md that follows "Adding an estimator is one file and one line"."""
    text = (ROOT / "docs" / "estimators.md").read_text(encoding="utf-8")
    after = text.split("**Adding an estimator is one file and one line.**", 1)[1]
    return after.split("```python\n", 1)[1].split("```", 1)[0]


@pytest.fixture
def user_estimator():
    namespace = {}
    exec(compile(readme_example(), "docs/estimators.md", "exec"), namespace)  # registers "ema-difference"
    yield REGISTRY["ema-difference"], namespace["ExponentialDifference"]
    del REGISTRY["ema-difference"]


def test_a_users_estimator_registers_runs_streams_and_tunes(user_estimator, model, run):
    user_estimator, ExponentialDifference = user_estimator
    log, v_true = run
    v_hat = estimate_velocities(model, log, "ema-difference", alpha=0.3)
    stream = user_estimator.stream(model, dt=0.004, alpha=0.3)
    stream.reset(log.q[0])
    np.testing.assert_allclose(stream.update(log.q[1], dt=log.t[1] - log.t[0]), v_hat[1], rtol=0, atol=1e-15)
    tuned = tune_estimator("ema-difference", model, [(log, v_true)], n_trials=12, seed=0)
    assert 0.01 <= tuned.keywords["alpha"] <= 1.0
    from rovo.tuning import score_estimator

    assert tuned.score <= score_estimator("ema-difference", model, [(log, v_true)], {"alpha": 0.3}) + 1e-12
    out = CliRunner().invoke(app, ["estimate", "--list-methods"])
    assert "ema-difference" in out.output and "alpha" in out.output
    with pytest.raises(ValueError, match="already registered"):
        register("ema-difference", ExponentialDifference, "twice")


def test_more_tuning_trials_extend_fewer_and_never_end_worse(model, run):
    """A tuning of n trials is the first n trials of a longer one with the same seed (a start independent of the budget)."""
    log, v_true = run
    short, long = (tune_estimator("observer-dob", model, [(log, v_true)], n_trials=n, seed=3) for n in (7, 14))
    assert long.trials[:7] == short.trials and len(long.trials) == 14
    assert long.score <= short.score == min(value for _, value in short.trials)


def test_tuning_respects_the_explicit_limit(model, run):
    """The filter (3.11c) is explicit in K_f: the search never leaves K_f * dt below the limit."""
    from rovo.tuning.estimators import search_space

    log, _ = run
    dt_min = float(np.min(np.diff(log.t)))
    (dim,) = search_space("filtered-difference", model, 2, dt_min)
    assert dim.high * dt_min < rovo.observers.EXPLICIT_LIMIT
    (k,) = search_space("observer", model, 2, dt_min)
    assert k.high == 1000.0  # ZOH by default: no limit
    (k,) = search_space("observer", model, 2, dt_min, fixed={"discretisation": "euler"})
    assert k.high * dt_min < rovo.observers.EXPLICIT_LIMIT


# -- every Estimator subclass of rovo, registered or not ------------------------------------


def _estimator_classes() -> set[type]:
    """Every :class:`~rovo.observers.base.Estimator` class of rovo one can build, found by importing each module.

    One can build a class that is not abstract and is itself a dataclass (made by
    :func:`~rovo.observers.base.estimator`), not a base that only shares code.
    """
    import importlib
    import inspect
    import pkgutil

    from rovo.observers.base import Estimator

    for info in pkgutil.walk_packages(rovo.__path__, "rovo."):
        try:
            importlib.import_module(info.name)
        except ModuleNotFoundError as exc:  # an optional third-party package (MuJoCo, Pinocchio) that is not installed
            if exc.name.startswith("rovo"):
                raise
    found, todo = set(), [Estimator]
    while todo:
        for sub in todo.pop().__subclasses__():
            todo.append(sub)
            if not inspect.isabstract(sub) and "__dataclass_params__" in vars(sub) and sub.__module__.startswith("rovo."):
                found.add(sub)
    return found


class _MarkNothing:
    """A guard of :class:`~rovo.observers.quarantine.Quarantined` that never quarantines a run."""

    def mark(self, x, capped=True):
        return np.zeros(np.shape(x)[0], dtype=bool)


def _unregistered_examples():
    """Class name -> (estimator, model): one built example of every estimator that is not in the registry."""
    from rovo.observers import LinearFullOrderObserver, LinearReducedOrderObserver, ParameterAdaptation
    from rovo.observers import ReducedOrderObserver, SlotineLiAdaptation
    from rovo.observers.quarantine import Quarantined
    from rovo.sim.trajectories import HeldSetPoints, quintic_test_trajectory

    payload, servo, puma = (rovo.models.load(name) for name in ("puma560-2dof-payload", "servo", "puma560-2dof"))
    held = HeldSetPoints(quintic_test_trajectory(), 0.012)
    return {
        "SlotineLiAdaptation": (SlotineLiAdaptation(ParameterAdaptation(payload, 5.0), [30.0, 20.0], held), payload),
        "LinearFullOrderObserver": (LinearFullOrderObserver.from_poles(servo, [-20.0, -25.0]), servo),
        "LinearReducedOrderObserver": (LinearReducedOrderObserver.from_pole(servo, -20.0), servo),
        "Quarantined": (Quarantined(ReducedOrderObserver(puma, [20.0, 20.0]), _MarkNothing()), puma),
    }


def _jittered_run(model, n=300, seed=2):
    """Smooth positions with noise, gravity torques and jittered periods on ``model`` (no dynamics needed here)."""
    rng = np.random.default_rng(seed)
    dts = 0.004 + rng.uniform(-4e-4, 4e-4, n - 1)
    t = np.r_[0.0, np.cumsum(dts)]
    q = 0.3 * np.sin(np.outer(t, 1.0 + np.arange(model.n_dof))) + 1e-3 * rng.standard_normal((n, model.n_dof))
    tau = np.asarray(model.g(q)) + rng.standard_normal((n, model.n_dof))
    return t, q, tau


def test_every_estimator_subclass_is_registered_or_has_an_example():
    """Nothing escapes the contract: a new Estimator subclass must be registered or added to the examples."""
    registered = {spec.functional for spec in REGISTRY.values()}
    names = {cls.__name__ for cls in _estimator_classes() - registered}
    assert names == set(_unregistered_examples())
    assert len(registered) == len(REGISTRY) == 12


@pytest.mark.parametrize("cls", sorted(_estimator_classes(), key=lambda c: c.__name__), ids=lambda c: c.__name__)
def test_declared_parameters_are_the_fields_with_their_defaults(cls):
    """A parameter or option is declared once: the field of that name exists and has the declared default."""
    from dataclasses import MISSING, fields

    by_name = {f.name: f for f in fields(cls)}
    for d in (*cls.parameters, *cls.options):
        if isinstance(getattr(cls, d.name, None), property):  # held by a part (Γ of the adaptation)
            continue
        assert d.name in by_name, f"{cls.__name__}.{d.name} is declared but is no field"
        expected = MISSING if d.default is None else d.default
        assert by_name[d.name].default == expected, (cls.__name__, d.name)


@pytest.mark.parametrize("name", list(_unregistered_examples()))
def test_an_unregistered_estimator_streams_as_it_steps(name):
    """The batched step and the stream (or, for a batch-only wrapper, the estimator it wraps) agree to 1e-12."""
    estimator, model = _unregistered_examples()[name]
    t, q, tau = _jittered_run(model)
    state, batch = estimator.init(q[:1]), [np.zeros((1, model.n_dof))]
    for i in range(1, len(t)):
        state, out = estimator.step(state, q[i:i + 1], tau[i - 1:i], t[i] - t[i - 1])
        batch.append(np.asarray(out.v_hat))
    batch = np.concatenate(batch)
    reference = estimator.inner if name == "Quarantined" else estimator
    stream = reference.stream(0.004)
    got = [stream.reset(q[0])] + [stream.update(q[i], tau[i - 1], dt=t[i] - t[i - 1]) for i in range(1, len(t))]
    np.testing.assert_allclose(np.array(got), batch, rtol=0, atol=1e-12)
    assert np.all(np.isfinite(batch)) and np.ptp(batch) > 0


def _bad_updates(n: int):
    """Bad ``update`` arguments for an ``n``-joint estimator and the words of their errors."""
    return [
        (dict(q="12"), "q must be"),
        (dict(q=[1.0] * (n + 1)), f"q must have {n} entr"),
        (dict(q=[np.nan] * n), "q must be finite"),
        (dict(q=[True] * n), f"q must be a sequence of {n} real numbers"),
        (dict(tau_prev=[1.0] * (n + 1)), f"tau_prev must have {n} entr"),
        (dict(dt=True), "dt must be a number of seconds"),
        (dict(dt="0.004"), "dt must be a number of seconds"),
        (dict(dt=-0.004), "dt must be finite and > 0"),
    ]


@pytest.mark.parametrize("name", [n for n in _unregistered_examples() if n != "Quarantined"])
def test_an_unregistered_estimator_refuses_bad_input_and_keeps_its_state(name):
    estimator, model = _unregistered_examples()[name]
    n = model.n_dof
    stream = estimator.stream(0.004)
    stream.reset([0.1] * n)
    stream.update([0.1] * n, [1.0] * n)
    before = stream.state
    for bad, words in _bad_updates(n):
        args = {"q": [0.1] * n, "tau_prev": [1.0] * n, **bad}
        with pytest.raises(ValueError, match=words):
            stream.update(args.pop("q"), args.pop("tau_prev"), **args)
        for old, new in zip(before, stream.state):
            np.testing.assert_array_equal(old, new)
