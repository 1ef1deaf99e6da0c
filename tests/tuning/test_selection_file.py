"""A selection kept in a file: written, read back, the same estimates to the last digit; a bad file is named and explained."""

from __future__ import annotations

import json

import numpy as np
import pytest

import rovo
from rovo.studies.excitation import synthesize_logs
from rovo.tuning.selection_file import SelectionFileError, load_selection, save_selection


@pytest.fixture(scope="module")
def chosen():
    model = rovo.models.load("puma560-2dof")
    (rec,) = synthesize_logs(model, n_logs=1, duration=6.0, rate=250.0, seed=3)
    sel = rovo.select_estimator(model, rec.log, methods=["kalman-ca", "levant", "savitzky-golay", "high-gain"])
    return model, rec.log, sel


def test_a_saved_selection_gives_the_same_estimates_to_the_last_digit(chosen, tmp_path):
    model, log, sel = chosen
    path = save_selection(sel, tmp_path / "sel.json", log, "run.csv")
    saved = rovo.load_selection(path)
    assert saved.methods == sel.methods
    assert [c.keywords for c in saved.choices] == [c.keywords for c in sel.choices]
    np.testing.assert_array_equal(saved.estimate(model, log), sel.estimate(log))
    # and as a stream in a loop: the selecting run's stream, sample by sample
    a, b = sel.streaming(0.004), saved.stream(model, dt=0.004)
    offline = sel.estimate(log)  # compiled passes for the model-free joints: the stream's numbers to rounding
    np.testing.assert_array_equal(a.reset(log.q[0]), b.reset(log.q[0]))
    for i in range(1, 300):
        dt = float(log.t[i] - log.t[i - 1])
        streamed = a.update(log.q[i], log.tau[i - 1], dt=dt)
        np.testing.assert_array_equal(streamed, b.update(log.q[i], log.tau[i - 1], dt=dt))
        np.testing.assert_allclose(offline[i], streamed, rtol=0, atol=1e-12)
    record = json.loads(path.read_text())
    assert record["log"] == {"source": "run.csv", "rows": len(log), "start_s": float(log.t[0]),
                             "duration_s": float(log.t[-1] - log.t[0])}
    for c, joint in zip(sel.choices, record["joints"]):
        assert (joint["method"], joint["rms"], joint["rms_bound"]) == (c.method, c.rms, c.rms_bound)


def broken(path, change) -> str:
    record = json.loads(path.read_text())
    change(record)
    path.write_text(json.dumps(record))
    return str(path)


@pytest.mark.parametrize("change, words", [
    (lambda r: r.update(n_dof=3), "n_dof = 3 but 2 joints"),
    (lambda r: r["joints"][1].update(method="kalman-xx"), "unknown method 'kalman-xx'"),
    (lambda r: r["joints"][0]["parameters"].update(gain=1.0), "takes no parameter gain"),
    (lambda r: r["joints"][0].update(joint=0) or r["joints"][1].update(joint=0), "each of 0..1 must appear once"),
    (lambda r: r.update(version=7), "version 7"),
    (lambda r: r.update(format="other"), "not a rovo selection file"),
    (lambda r: r["joints"][0].pop("parameters"), "lacks parameters"),
])
def test_a_corrupt_selection_file_is_named_with_its_problem(chosen, tmp_path, change, words):
    model, log, sel = chosen
    path = save_selection(sel, tmp_path / "sel.json", log)
    with pytest.raises(SelectionFileError, match=words) as info:
        load_selection(broken(path, change))
    assert str(path) in str(info.value)


def test_a_selection_of_another_arm_is_refused(chosen, tmp_path):
    model, log, sel = chosen
    saved = load_selection(save_selection(sel, tmp_path / "sel.json", log))
    with pytest.raises(ValueError, match="the selection has 2 joints but the model 'puma560-3dof-planar' has 3"):
        saved.stream(rovo.models.load("puma560-3dof-planar"), dt=0.004)
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(SelectionFileError, match="is not a JSON selection file"):
        load_selection(tmp_path / "bad.json")
