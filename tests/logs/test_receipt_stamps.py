"""Logs stamped by a PC on receipt: the generator, and --repair rebuilding the robot's tick grid, against the true ticks."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from rovo.cli import app
from rovo.logs import Log, write_log
from rovo.logs.artefacts import add_logging_artefacts, receipt_stamped
from rovo.logs.repair import repair_log
from rovo.logs.timing import RECEIPT_SPREAD, receipt_grid

RATE = 1000.0
LATENCY = (1e-4, 1e-3)  # s: 0.1-1 ms at 1 kHz, 90 % of a period


def clean_log(rows=10_000, seed=7):
    """A smooth two-joint motion at 1 kHz with sensor noise (no two rows equal) and a torque."""
    t = np.arange(rows) / RATE
    q = np.stack([0.8 * np.sin(2 * np.pi * 0.3 * t) + 0.3 * np.sin(2 * np.pi * 1.0 * t + 1.0),
                  0.5 * np.cos(2 * np.pi * 0.7 * t) + 1.0], -1)
    q = q + 1e-3 * np.random.default_rng(seed).standard_normal(q.shape)
    return Log(t, q, np.stack([np.sin(t), np.cos(t)], -1))


def off_tick(times, truth):
    """``(common offset, |error| after removing it)``: the stamps' least delay is common to all and not in the log."""
    err = times - truth
    offset = float(np.median(err))
    return offset, np.abs(err - offset)


def test_the_receipt_stamped_generator_has_the_requested_artefacts():
    clean = clean_log()
    art = receipt_stamped(clean, 3)
    delay = art.log.t - art.tick_times
    assert LATENCY[0] <= delay.min() and delay.max() <= LATENCY[1]
    assert abs(np.mean(delay) - np.mean(LATENCY)) < 1e-5  # uniform: its mean is the middle
    np.testing.assert_array_equal(art.tick_times, clean.t[art.ticks])
    assert 0.05 < art.repeated.mean() < 0.07 and 0.06 < art.gaps / (len(art.log) - 1) < 0.08
    assert set(np.diff(art.ticks)) == {1, 2, 3} and np.all(np.diff(art.log.t) > 0)
    np.testing.assert_array_equal(art.log.q[1:][art.repeated[1:]], art.log.q[:-1][art.repeated[1:]])
    # without latency the generator draws what it drew before (the benchmark's logs stay as they were)
    a, b = add_logging_artefacts(clean, 5), add_logging_artefacts(clean, 5, latency=(0, 0))
    np.testing.assert_array_equal(a.log.t, b.log.t)
    with pytest.raises(ValueError, match="latency"):
        add_logging_artefacts(clean, 5, latency=(0.5, 0.2))
    with pytest.raises(ValueError, match="before the previous one"):
        add_logging_artefacts(clean, 5, jitter=0.2, latency=(0.0, 0.95))


@pytest.mark.parametrize("seed", [211, 307, 401])
def test_repair_puts_99_percent_of_pc_stamps_within_10_us_of_their_tick(seed):
    art = receipt_stamped(clean_log(), seed)
    rep = repair_log(art.log)
    kept = ~art.repeated
    assert rep.dropped_rows == tuple(np.nonzero(art.repeated)[0] + 1)
    assert rep.grid == "receipt" and rep.snapped
    offset, error = off_tick(rep.log.t, art.tick_times[kept])
    assert np.mean(error < 10e-6) >= 0.99, np.quantile(error, 0.99)
    # the common offset left is the least delay (not in the log), the period the robot's
    assert LATENCY[0] - 1e-6 <= offset <= LATENCY[0] + 10e-6
    assert rep.period == pytest.approx(1 / RATE, rel=1e-6)
    np.testing.assert_array_equal(np.rint(np.diff(rep.log.t) * RATE), np.diff(art.ticks[kept]))
    # the shifts reported are the delays above the least one
    above = (art.log.t - art.tick_times)[kept] - offset
    assert abs(rep.median_shift - np.median(above)) < 10e-6 and abs(rep.max_shift - above.max()) < 10e-6
    assert any("median shift" in line and "rebuilt" in line for line in rep.changes())


def test_a_pc_clock_running_50_ppm_fast_is_absorbed_in_the_period():
    art = receipt_stamped(clean_log(), 523)
    drift = 1 + 50e-6  # 0.5 ms over the log: half a period
    rep = repair_log(Log(art.log.t * drift, art.log.q, art.log.tau))
    _, error = off_tick(rep.log.t, art.tick_times[~art.repeated] * drift)
    assert np.mean(error < 10e-6) >= 0.99
    assert rep.period == pytest.approx(drift / RATE, rel=2e-6)


def test_samples_that_waited_in_a_queue_get_the_ticks_before_the_next_one():
    """Five consecutive samples received together 4 ms late: each takes the tick before its successor's."""
    art = receipt_stamped(clean_log(), 617, repeat_fraction=0.0, gap_fraction=0.0)
    t = art.log.t.copy()
    burst = np.arange(5000, 5005)
    t[burst] = t[burst[-1]] + 1e-6 * np.arange(-4, 1)
    grid = receipt_grid(t)
    np.testing.assert_array_equal(grid.ticks, art.ticks)


def test_delays_that_fill_the_period_cannot_be_told_apart_and_stamps_are_kept():
    art = receipt_stamped(clean_log(), 719, latency=(0.0, 0.999e-3))
    assert receipt_grid(art.log.t[~art.repeated]).spread >= RECEIPT_SPREAD
    rep = repair_log(art.log)
    assert not rep.snapped and rep.grid is None and "stamps taken on receipt" in rep.reason
    np.testing.assert_array_equal(rep.log.t, art.log.t[~art.repeated])


def test_cli_inspect_repairs_a_pc_stamped_log_and_reports_the_shifts(tmp_path):
    art = receipt_stamped(clean_log(4000), 829)
    write_log(tmp_path / "pc.csv", art.log)
    res = CliRunner().invoke(app, ["inspect", str(tmp_path / "pc.csv"), "--json", "--repair",
                                   "-o", str(tmp_path / "fixed.csv")])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)["repair"]
    assert out["grid"] == "receipt" and out["snapped"]
    delay = (art.log.t - art.tick_times)[~art.repeated]
    assert abs(out["median_shift_s"] - np.median(delay - delay.min())) < 10e-6
    fixed = np.loadtxt(tmp_path / "fixed.csv", delimiter=",", skiprows=1)
    _, error = off_tick(fixed[:, 0], art.tick_times[~art.repeated])
    assert np.mean(error < 10e-6) >= 0.99
