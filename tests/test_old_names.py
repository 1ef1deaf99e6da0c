"""rovo 0.1's import paths and estimator names keep working, each with a DeprecationWarning naming its new place."""

from __future__ import annotations

import doctest
import importlib

import numpy as np
import pytest

import rovo
from rovo._compat import MOVED_MODULES
from rovo.observers import BackwardDifference, FilteredDifference, ReducedOrderObserver

PUMA = rovo.models.load("puma560-2dof")


@pytest.mark.parametrize("old", ["rovo.readers", "rovo.experiments.tracking", "rovo.benchmark", "rovo.offline"])
def test_an_old_module_path_is_the_new_module(old):
    import sys

    sys.modules.pop(old, None)
    with pytest.warns(DeprecationWarning, match=f"{old} has moved to {MOVED_MODULES[old]}"):
        module = importlib.import_module(old)
    assert module is importlib.import_module(MOVED_MODULES[old])


@pytest.mark.parametrize("module, old, new", [
    ("rovo.observers", "ReducedOrder", ReducedOrderObserver),
    ("rovo.observers.ekf", "ExtendedKalman", rovo.observers.ExtendedKalmanFilter),
    ("rovo.observers.linear_servo", "LinearReducedOrder", rovo.observers.LinearReducedOrderObserver),
    ("rovo.observers.disturbance", "DisturbanceReducedOrder", rovo.observers.DisturbanceObserver),
])
def test_a_renamed_estimator_is_the_new_class(module, old, new):
    with pytest.warns(DeprecationWarning, match=f"{module}.{old} has moved to .*{new.__name__}"):
        assert getattr(importlib.import_module(module), old) is new


def test_the_old_streaming_constructors_give_the_stream_of_the_new_class():
    q, tau = [0.1, 0.2], [30.0, 8.0]
    new = ReducedOrderObserver(PUMA, [20.0, 20.0]).stream(0.004)
    for call in (lambda: ReducedOrderObserver(PUMA, K=[20.0, 20.0], dt=0.004),
                 lambda: ReducedOrderObserver(PUMA, [20.0, 20.0], 0.004)):
        with pytest.warns(DeprecationWarning, match=r"ReducedOrderObserver\(\.\.\.\)\.stream\(dt\)"):
            old = call()
        for stream in (old, new):
            stream.reset(q)
        assert old.update(q, tau).tolist() == new.update(q, tau).tolist()
    assert ReducedOrderObserver(PUMA, [20.0, 20.0], "zoh").discretisation == "zoh"  # a string there is no period
    with pytest.warns(DeprecationWarning, match="FilteredDifference"):
        filtered = rovo.FilteredDifferenceEstimator(PUMA, [30.0, 20.0], 0.004)
    assert isinstance(filtered.estimator, FilteredDifference)
    with pytest.warns(DeprecationWarning, match="BackwardDifference"):
        backward = rovo.observers.BackwardDifferenceEstimator(2, 0.004)
    assert isinstance(backward.estimator, BackwardDifference)


def test_the_old_adaptive_observer_is_the_new_one():
    model = rovo.models.load("puma560-2dof-payload")
    with pytest.warns(DeprecationWarning, match="AdaptiveObserver"):
        old_class = rovo.observers.AdaptiveReducedOrder
    old = old_class(rovo.observers.ParameterAdaptation(model, 5.0, (0.0, 5.0)), [30.0, 20.0], "zoh", "euler")
    assert isinstance(old, rovo.AdaptiveObserver) and (old.discretisation, old.law, old.reference) == ("zoh", "euler", None)
    np.testing.assert_array_equal(old.K, [30.0, 20.0])
    np.testing.assert_array_equal(old.adaptation.gamma, [5.0])
    np.testing.assert_array_equal(old.adaptation.bounds[1], [5.0])


@pytest.mark.parametrize("module", ["rovo", "rovo.observers.reduced_order", "rovo.observers.disturbance",
                                    "rovo.observers.ekf", "rovo.observers.adaptive", "rovo.observers.linear_servo",
                                    "rovo.observers.whole_log"])
def test_the_docstring_examples_run(module):
    result = doctest.testmod(importlib.import_module(module), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0
