"""Noise characterisation of Appendix A: accuracy on known noise, flatness, the CLI and its errors."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy import signal
from typer.testing import CliRunner

from rovo.logs import noise as nc
from rovo.cli import app
from rovo.logs.sensor import PositionSensor

runner = CliRunner()

SIGMA_DEG = 0.0818
FS = 150.0
N = 1650  # 11 s at 150 Hz


def motion_plus_noise(rng, noise_deg, n=N, fs=FS, joints=2):
    """A slow motion (below 2 Hz, tens of degrees) plus the given noise (deg), written here independently."""
    t = np.arange(n) / fs
    q = np.zeros((n, joints))
    for j in range(joints):
        for _ in range(3):
            q[:, j] += np.deg2rad(rng.uniform(5, 20)) * np.sin(2 * np.pi * rng.uniform(0.1, 1.8) * t + rng.uniform(0, 6.3))
    return t, q + np.deg2rad(noise_deg)


def white_records(seed=0, ensembles=20, sigma_deg=SIGMA_DEG):
    rng = np.random.default_rng(seed)
    return [motion_plus_noise(rng, sigma_deg * rng.standard_normal((N, 2))) for _ in range(ensembles)]


@pytest.fixture(scope="module")
def white_result():
    return nc.characterise(white_records())


def test_white_noise_sigmas_within_5_percent(white_result):
    r = white_result
    expected_band = SIGMA_DEG * np.sqrt((75.0 - 30.0) / 75.0)  # the band's share of a flat spectrum
    assert r.fs == pytest.approx(FS) and r.band == (30.0, 75.0)
    np.testing.assert_allclose(r.sigma_full_deg, SIGMA_DEG, rtol=0.05)
    np.testing.assert_allclose(r.sigma_band_deg, expected_band, rtol=0.05)
    assert r.flat and np.all(r.flatness_db < 1.5)
    # the flat level is the one-sided density of white noise, 2 sigma^2 / fs
    np.testing.assert_allclose(r.psd_level, 2 * np.deg2rad(SIGMA_DEG) ** 2 / FS, rtol=0.1)


def test_result_converts_to_a_position_sensor(white_result):
    r = white_result
    s = r.sensor()
    assert isinstance(s, PositionSensor) and s.std == pytest.approx(float(np.max(r.sigma_full)))
    assert r.sensor(1).std == pytest.approx(float(r.sigma_full[1]))
    assert r.sensor(0, estimate="band").std == pytest.approx(float(r.sigma_band[0]))
    assert s.std == pytest.approx(np.deg2rad(SIGMA_DEG), rel=0.05)
    with pytest.raises(ValueError, match="joint"):
        r.sensor(2)


def test_json_and_density(white_result):
    payload = white_result.to_json()
    assert json.loads(json.dumps(payload)) == payload
    assert payload["files"] == 20 and payload["band_hz"] == [30.0, 75.0] and payload["flat"] is True
    x, empirical, normal = white_result.density_deg(0)
    dx = x[1] - x[0]
    assert empirical.sum() * dx == pytest.approx(1.0, abs=0.01)
    assert np.abs(empirical - normal).max() < 0.1 * normal.max()


def test_separation_is_zero_phase():
    t = np.arange(N) / FS
    slow = np.sin(2 * np.pi * 5 * t)
    fast = 0.01 * np.sin(2 * np.pi * 50 * t + 0.3)
    taps = nc.separation_filter(FS, 30.0)
    assert taps.size == 257
    # the slow motion is removed (passband ripple of the low-pass, ~1e-4) and the fast part passes
    # unchanged and without a delay (stopband ripple, ~2e-3)
    w_slow = nc.separate_noise(slow[:, None], taps)[:, 0]
    w_fast = nc.separate_noise(fast[:, None], taps)[:, 0]
    assert w_slow.size == N - 256
    assert np.abs(w_slow).max() < 1e-3
    np.testing.assert_allclose(w_fast, fast[128 : N - 128], rtol=0, atol=5e-3 * 0.01)


def test_coloured_noise_is_not_flat():
    rng = np.random.default_rng(1)
    b, a = signal.butter(2, 40.0, fs=FS)  # a corner inside the band
    records = [motion_plus_noise(rng, SIGMA_DEG * signal.lfilter(b, a, rng.standard_normal((N, 2)), axis=0)) for _ in range(20)]
    r = nc.characterise(records)
    assert not r.flat and np.all(r.flatness_db > r.flatness_threshold_db)


def test_synthesize_is_reproducible_and_round_trips(tmp_path):
    a = nc.synthesize(seed=4, ensembles=2, joints=3)
    b = nc.synthesize(seed=4, ensembles=2, joints=3)
    assert all(np.array_equal(x[1], y[1]) for x, y in zip(a, b))
    paths = nc.write_synthetic_logs(tmp_path, seed=4, ensembles=2, joints=3)
    t, q = nc.read_position_log(paths[1])
    assert np.array_equal(t, a[1][0]) and np.array_equal(q, a[1][1]) and q.shape == (1650, 3)


# --------------------------------------------------------------------------- CLI


@pytest.fixture(scope="module")
def synthetic_logs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("logs")
    res = runner.invoke(app, ["noise", "--synthesize", "--out", str(folder), "--seed", "7"])
    assert res.exit_code == 0, res.output
    paths = sorted(folder.glob("*.csv"))
    assert len(paths) == 20
    return paths


def test_cli_synthesize_then_analyse(synthetic_logs, tmp_path):
    out = tmp_path / "figs"
    res = runner.invoke(app, ["noise", *map(str, synthetic_logs), "--band", "30,75", "--json", "--out", str(out)])
    assert res.exit_code == 0, res.output
    payload = json.loads(res.stdout)
    for key in ("files", "fs_hz", "band_hz", "sigma_band_deg", "sigma_full_deg", "flat", "flatness_db"):
        assert key in payload, key
    assert payload["files"] == 20 and payload["fs_hz"] == pytest.approx(150.0) and payload["band_hz"] == [30.0, 75.0]
    np.testing.assert_allclose(payload["sigma_full_deg"], SIGMA_DEG, rtol=0.05)
    np.testing.assert_allclose(payload["sigma_band_deg"], SIGMA_DEG * np.sqrt(45 / 75), rtol=0.05)
    assert payload["flat"] is True
    for name in ("noise_psd.png", "noise_density.png", "noise.json"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name


def test_cli_table_output(synthetic_logs):
    res = runner.invoke(app, ["noise", *map(str, synthetic_logs[:3])])
    assert res.exit_code == 0, res.output
    assert "sigma_full_deg" in res.stdout and "flat" in res.stdout


def _log_text(n=600, fs=150.0, header="t,q1", value_at_row_10=None, time_at_row_10=None):
    """A small log; optionally one bad value (column q1) or time on data row 10."""
    t = np.arange(n) / fs
    if time_at_row_10 is not None:
        t[9] = time_at_row_10(t)
    joints = header.count(",")
    rows = [",".join([repr(ti)] + [repr(0.001 * math.sin(ti))] * joints) for ti in t.tolist()]
    if value_at_row_10 is not None:
        rows[9] = ",".join([repr(float(t[9])), value_at_row_10] + ["0.0"] * (joints - 1))
    return header + "\n" + "\n".join(rows) + "\n"


@pytest.mark.parametrize(
    "case, expected",
    [
        ("missing-file", "file not found"),
        ("missing-column", "missing column q2"),
        ("non-numeric", "non-numeric value 'abc'"),
        ("non-finite", "non-finite value 'nan'"),
        ("non-increasing", "time does not strictly increase"),
        ("too-short", "record too short"),
        ("rates-differ", "sampling rate"),
        ("band-above-nyquist", "band edges must lie in"),
        ("band-at-zero", "band edges must lie in"),
        ("band-not-increasing", "band edges must increase"),
        ("band-one-number", "--band must be two numbers"),
        ("not-uniform", "sampling is not uniform"),
        ("no-files", "give at least one LOG file"),
    ],
)
def test_cli_bad_input_is_one_line_exit_2(case, expected, synthetic_logs, tmp_path):
    good = str(synthetic_logs[0])
    bad_log = {
        "missing-column": dict(header="t,q1,q3"),
        "non-numeric": dict(value_at_row_10="abc"),
        "non-finite": dict(value_at_row_10="nan"),
        "non-increasing": dict(time_at_row_10=lambda t: t[7]),
        "too-short": dict(n=300),
        "rates-differ": dict(n=1100, fs=100.0, header="t,q1,q2"),
        "not-uniform": dict(time_at_row_10=lambda t: t[9] + 0.2 / 150),  # one period 20 % long
    }
    path = tmp_path / "log.csv"
    if case in bad_log:
        path.write_text(_log_text(**bad_log[case]))
    args = {
        "missing-file": [str(tmp_path / "nope.csv")],
        "rates-differ": [good, str(path)],
        "band-above-nyquist": [good, "--band", "30,80"],
        "band-at-zero": [good, "--band", "0,75"],
        "band-not-increasing": [good, "--band", "60,40"],
        "band-one-number": [good, "--band", "30"],
        "no-files": [],
    }.get(case, [str(path)])
    out = tmp_path / "out"
    res = runner.invoke(app, ["noise", *args, "--json", "--out", str(out)])
    assert res.exit_code == 2, (case, res.output)
    assert res.stderr.startswith("error: ") and res.stderr.count("\n") == 1, res.stderr
    assert expected in res.stderr, res.stderr
    assert res.stdout == "" and not out.exists()  # no partial output


def test_cli_synthesize_bad_options(tmp_path):
    res = runner.invoke(app, ["noise", "--synthesize", "--out", str(tmp_path / "s"), "--ensembles", "0"])
    assert res.exit_code == 2 and "ensembles must be a positive integer" in res.stderr
    assert not (tmp_path / "s").exists()
    res = runner.invoke(app, ["noise", "--synthesize"])
    assert res.exit_code == 2 and "--out" in res.stderr
    res = runner.invoke(app, ["noise", "x.csv", "--seed", "3"])
    assert res.exit_code == 2 and "--seed applies only with --synthesize" in res.stderr
