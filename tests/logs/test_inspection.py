"""Inspecting and repairing logs: timing, encoder step, noise σ, torque residual, against simulated logs with known artefacts."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

import rovo
from rovo.cli import app
from rovo.logs.encoder import encoder_step, position_noise
from rovo.studies.excitation import synthesize_logs
from rovo.logs.inspection import inspect_log
from rovo.logs import Log, read_log, write_log
from rovo.logs.artefacts import add_logging_artefacts
from rovo.logs.repair import repair_log
from rovo.logs.timing import repeated_rows, tick_grid

runner = CliRunner()
SIGMA = float(np.deg2rad(0.0818))


def smooth_motion(rows=7500, rate=250.0):
    """A smooth two-joint motion (rad) on a uniform grid, like the thesis's test motions."""
    t = np.arange(rows) / rate
    q = np.stack([0.8 * np.sin(2 * np.pi * 0.3 * t) + 0.3 * np.sin(2 * np.pi * 1.0 * t + 1.0),
                  0.5 * np.cos(2 * np.pi * 0.7 * t) + 1.0], -1)
    return t, q


def measured(q, sigma, step, seed=0):
    x = q + sigma * np.random.default_rng(seed).standard_normal(q.shape)
    return x if step is None else np.round(x / step) * step


# --- the sensor: encoder step and noise σ ------------------------------------------

CASES = [  # sigma (rad), encoder step (rad): noise alone, fine encoder, step ~ 1.5 sigma, step >> sigma
    (SIGMA, None),
    (1e-3, 2 * np.pi / 2**16),
    (1e-3, 2 * np.pi / 2**12),
]


@pytest.mark.parametrize("sigma, step", CASES)
def test_noise_sigma_and_encoder_step_come_back(sigma, step):
    _, q = smooth_motion()
    found = position_noise(measured(q, sigma, step))
    if step is None:
        assert np.all(np.isnan(found.step))
    else:
        np.testing.assert_allclose(found.step, step, rtol=1e-9)
    np.testing.assert_allclose(found.sigma, sigma, rtol=0.04)
    assert np.all(found.resolved)


def test_an_encoder_coarser_than_the_noise_is_found_and_sigma_is_flagged_unresolved():
    _, q = smooth_motion()
    step = 2 * np.pi / 2**12
    found = position_noise(measured(q, 1e-4, step))
    np.testing.assert_allclose(found.step, step, rtol=1e-9)
    assert not np.any(found.resolved)
    # what is left is the quantisation error of a moving joint, s / sqrt(12)
    np.testing.assert_allclose(found.sigma_total, step / np.sqrt(12), rtol=0.25)


def test_continuous_positions_have_no_step_and_printed_decimals_are_the_step():
    _, q = smooth_motion(3000)
    x = measured(q, SIGMA, None)
    assert encoder_step(x[:, 0]) is None
    printed = np.array([float(f"{v:.6f}") for v in x[:, 0]])
    assert encoder_step(printed) == pytest.approx(1e-6, rel=1e-6)


# --- timing: the tick grid, repeats and gaps -----------------------------------------


@pytest.fixture(scope="module")
def excitation():
    """A 12 s closed-loop excitation log of the PUMA (chapter-3 noise), clean and with logging artefacts."""
    model = rovo.models.load("puma560-2dof")
    rec = synthesize_logs(model, n_logs=1, duration=12.0, seed=2)[0]
    return model, rec.log, add_logging_artefacts(rec.log, np.random.default_rng(5))


def test_artefacts_have_the_requested_shares(excitation):
    _, clean, art = excitation
    intervals = len(art.log) - 1
    assert 0.04 < art.repeated.mean() < 0.08
    assert 0.05 < art.gaps / intervals < 0.09
    assert set(np.diff(art.ticks)) == {1, 2, 3}
    np.testing.assert_array_equal(art.log.q[~art.repeated], clean.q[art.ticks[~art.repeated]])


def test_the_tick_grid_finds_the_ticks_the_period_and_the_jitter(excitation):
    _, clean, art = excitation
    grid = tick_grid(art.log.t)
    np.testing.assert_array_equal(grid.ticks, art.ticks)
    assert grid.period == pytest.approx(0.004, rel=1e-5)
    assert grid.jitter_rms == pytest.approx(0.05 * 0.004, rel=0.1)
    assert grid.regular and grid.gap_rows.size == art.gaps
    assert grid.missing_ticks == art.ticks[-1] + 1 - len(art.log)
    np.testing.assert_array_equal(repeated_rows(art.log.q), np.nonzero(art.repeated)[0])


def test_noise_of_a_log_with_artefacts(excitation):
    _, clean, art = excitation
    found = inspect_log(art.log)
    # ~1800 second differences over consecutive ticks are left: a statistical error of ~2.5 %
    np.testing.assert_allclose(found.noise.sigma, SIGMA, rtol=0.08)
    assert found.repeated.size == art.repeated.sum()


def test_repair_drops_the_repeats_and_puts_every_row_back_on_its_tick(excitation):
    _, clean, art = excitation
    rep = repair_log(art.log)
    assert rep.dropped_rows == tuple(np.nonzero(art.repeated)[0] + 1)
    assert rep.snapped and rep.shifted_rows == len(rep.log)
    kept = art.ticks[~art.repeated]
    # the grid fitted to 2500 stamps of 200 µs jitter is placed to ~10 µs: 1/20 of the logged timestamps' error
    error = np.abs(rep.log.t - clean.t[kept])
    assert error.max() < 0.01 * 0.004 and error.max() < np.abs(art.log.t[~art.repeated] - clean.t[kept]).max() / 20
    np.testing.assert_allclose(np.diff(rep.log.t) / rep.period, np.diff(kept), rtol=0, atol=1e-9)
    np.testing.assert_array_equal(rep.log.q, clean.q[kept])
    np.testing.assert_array_equal(rep.log.tau, clean.tau[kept])
    shift = np.abs(rep.log.t - art.log.t[~art.repeated])
    assert rep.max_shift == shift.max() and rep.max_shift_row == np.nonzero(~art.repeated)[0][np.argmax(shift)] + 1
    assert any("dropped" in line for line in rep.changes()) and any("snapped" in line for line in rep.changes())


def test_repair_keeps_timestamps_that_wander_like_a_free_running_controller():
    rng = np.random.default_rng(0)
    t = np.cumsum(0.004 * (1 + 0.1 * rng.standard_normal(2000)))
    log = Log(t, np.cumsum(rng.standard_normal((2000, 2)), 0), np.zeros((2000, 2)))
    rep = repair_log(log)
    assert not rep.snapped and "not a logger's jitter" in rep.reason
    np.testing.assert_array_equal(rep.log.t, t)


# --- the torque residual ---------------------------------------------------------------


def test_the_torque_residual_of_the_true_model_is_small_and_of_a_wrong_one_is_not(excitation):
    model, clean, _ = excitation
    right = inspect_log(clean, model)
    wrong = inspect_log(clean, model.with_theta(model.theta * np.array([1, 1, 1, 1, 0.5, 0.5, 1, 1])))
    assert np.all(right.residual_relative < 0.01), right.residual_relative
    assert np.all(wrong.residual_rms > 10 * right.residual_rms)


# --- the command line -------------------------------------------------------------------


def test_cli_inspect_json_and_repair(excitation, tmp_path):
    model, clean, art = excitation
    path = tmp_path / "art.csv"
    write_log(path, art.log)
    res = runner.invoke(app, ["inspect", str(path), "--model", "puma560-2dof", "--json", "--repair", "-o", str(tmp_path / "fixed.csv")])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["rate_hz"] == pytest.approx(250, rel=1e-4) and out["regular_grid"]
    assert out["repeated_samples"]["count"] == art.repeated.sum()
    assert out["dropped_samples"]["gaps"] == art.gaps
    assert [j["name"] for j in out["joints"]] == ["q1", "q2"]
    assert all(abs(j["sigma_rad"] / SIGMA - 1) < 0.08 and j["encoder_step_rad"] is None for j in out["joints"])
    assert all(j["torque_residual_relative"] < 0.05 for j in out["joints"])
    assert out["repair"]["dropped_rows"] == (np.nonzero(art.repeated)[0] + 1).tolist()
    fixed = read_log(tmp_path / "fixed.csv", 2)
    assert len(fixed) == len(art.log) - art.repeated.sum()
    res = runner.invoke(app, ["inspect", str(path)])
    assert res.exit_code == 0 and "repeated samples" in res.output and "noise" in res.output


def test_cli_estimate_repair_reports_its_changes(excitation, tmp_path):
    _, _, art = excitation
    path = tmp_path / "art.csv"
    write_log(path, art.log)
    res = runner.invoke(app, ["estimate", str(path), "--model", "puma560-2dof", "--method", "difference", "--repair",
                              "-o", str(tmp_path / "v.csv")])
    assert res.exit_code == 0, res.output
    assert f"dropped {art.repeated.sum()} repeated sample(s)" in res.output and "snapped" in res.output
    assert len(np.loadtxt(tmp_path / "v.csv", delimiter=",", skiprows=1)) == \
        len(art.log) - art.repeated.sum()


def test_cli_inspect_output_needs_repair(tmp_path):
    (tmp_path / "x.csv").write_text("t,q1,tau1\n0,0,0\n0.004,0,0\n")
    res = runner.invoke(app, ["inspect", str(tmp_path / "x.csv"), "-o", str(tmp_path / "y.csv")])
    assert res.exit_code == 2 and "give --repair" in res.output
