"""The shipped Staubli TX40 log: its files, the joint-side conversion, the benchmark's cases and their reference."""

from __future__ import annotations

import csv
import fnmatch
import gzip
import tomllib
from pathlib import Path

import numpy as np
import pytest

import rovo
import rovo.datasets
from rovo.datasets.cases import PERTURBATIONS, make_case, reference_velocity
from rovo.logs import Log

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def log():
    return rovo.datasets.load("staubli-tx40")


def _motor_csv(part: str) -> np.ndarray:
    """The shipped CSV read with the csv module (not the loader's numpy path)."""
    with gzip.open(rovo.datasets.path("staubli-tx40", part), "rt") as handle:
        rows = list(csv.reader(handle))
    assert rows[0] == [f"Joint_{k}" for k in range(1, 7)]
    return np.array(rows[1:], dtype=float)


def test_the_log_is_on_the_joint_side_at_5_khz(log):
    assert isinstance(log, Log)
    assert log.q.shape == (45000, 6) and log.tau.shape == (45000, 6)
    np.testing.assert_allclose(np.diff(log.t), 2e-4, rtol=1e-9)
    assert log.joint_names == tuple(f"joint_{k}" for k in range(1, 7))
    q_m, tau_m = _motor_csv("positions"), _motor_csv("torques")
    # joints 1..5: q = q_m / r (+ offset); joint 6: motor 6 turns with joint 5, q6 = (q_m6 - 32 q5) / 32
    r = np.array([32, 32, 45, -48, 45, 32.0])
    np.testing.assert_allclose(log.q[:, :5], q_m[:, :5] / r[:5] + [0, -np.pi / 2, np.pi / 2, 0, 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(log.q[:, 5], (q_m[:, 5] - 32 * log.q[:, 4]) / 32, rtol=0, atol=1e-12)
    # tau = R^T tau_m: joint 5's torque also carries motor 6's
    np.testing.assert_allclose(log.tau[:, 4], 45 * tau_m[:, 4] + 32 * tau_m[:, 5], rtol=1e-12)
    np.testing.assert_allclose(log.tau[:, 3], -48 * tau_m[:, 3], rtol=1e-12)


def test_at_rest_the_shoulder_torque_is_the_urdfs_gravity(log):
    """The last 1.4 s the arm is still: the shoulder's torque there is gravity (a check of its ratio, sign and offset)."""
    arm = rovo.models.from_urdf(rovo.datasets.path("staubli-tx40", "urdf"), armature=0.01)
    rest = log.t > 7.6
    assert np.max(np.abs(np.diff(log.q[rest], axis=0))) < 1e-4
    g = arm.g(log.q[rest].mean(axis=0))
    measured = log.tau[rest].mean(axis=0)
    assert abs(g[1]) > 20  # the shoulder holds the arm out; a wrong sign or offset would flip or zero it
    assert measured[1] == pytest.approx(g[1], rel=0.2)


def test_paths_and_clear_errors():
    assert rovo.datasets.names() == ["staubli-tx40"]
    for part in ("urdf", "transmission", "notice"):
        assert rovo.datasets.path("staubli-tx40", part).is_file()
    assert "Apache" in rovo.datasets.path("staubli-tx40", "notice").read_text()
    with pytest.raises(ValueError, match="known: staubli-tx40"):
        rovo.datasets.load("tx90")
    with pytest.raises(ValueError, match="its parts: urdf, transmission, notice"):
        rovo.datasets.path("staubli-tx40", "meshes")
    with pytest.raises(ValueError, match="known: none, quantised, noise"):
        make_case(perturbation="blur")
    with pytest.raises(ValueError, match="must divide"):
        make_case(rate=300)


def test_every_shipped_file_is_package_data():
    """A wheel (or a fresh editable install) carries every file of the dataset folder."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    patterns = config["tool"]["setuptools"]["package-data"]["rovo.datasets"]
    folder = rovo.datasets.path("staubli-tx40", "urdf").parent
    files = [p.name for p in folder.iterdir() if p.is_file()]
    assert len(files) == 6
    for name in files:
        assert any(fnmatch.fnmatch(f"staubli_tx40/{name}", pattern) for pattern in patterns), name


def test_cases_are_decimated_split_and_perturbed(log):
    plain = make_case(rate=250.0)
    np.testing.assert_array_equal(plain.log.q, log.q[::20])
    np.testing.assert_array_equal(plain.log.tau, log.tau[::20])
    assert plain.first.log.t[-1] < 4.5 <= plain.second.log.t[0]
    assert len(plain.first.log) + len(plain.second.log) == len(plain.log) == 2250
    step = 2 * np.pi / 4096
    quantised = make_case(rate=1000.0, perturbation="quantised").log.q
    np.testing.assert_allclose(quantised / step, np.round(quantised / step), rtol=0, atol=1e-9)
    assert np.max(np.abs(quantised - log.q[::5])) <= step / 2 + 1e-12
    noisy, again = make_case(rate=250.0, perturbation="noise", seed=4), make_case(rate=250.0, perturbation="noise", seed=4)
    np.testing.assert_array_equal(noisy.log.q, again.log.q)
    assert np.std(noisy.log.q - log.q[::20]) == pytest.approx(np.deg2rad(0.0818), rel=0.05)
    assert set(PERTURBATIONS) == {"none", "quantised", "noise"}


def test_the_reference_differentiates_a_band_limited_motion():
    """On a 2 Hz + 5 Hz motion at 5 kHz the 50 Hz reference is the analytic velocity to well below its stated error."""
    t = np.arange(20000) / 5000.0
    q = np.stack([np.sin(2 * np.pi * 2 * t), 0.3 * np.cos(2 * np.pi * 5 * t)], axis=1)
    v = np.stack([2 * np.pi * 2 * np.cos(2 * np.pi * 2 * t), -0.3 * 2 * np.pi * 5 * np.sin(2 * np.pi * 5 * t)], axis=1)
    inner = slice(2000, -2000)
    np.testing.assert_allclose(reference_velocity(q, 5000.0)[inner], v[inner], rtol=0, atol=1e-3)


def test_the_cases_reference_is_the_full_rate_one_sampled(log):
    case = make_case(rate=1000.0)
    np.testing.assert_allclose(case.reference, reference_velocity(log.q, 5000.0)[::5], rtol=0, atol=0)
    # the reference follows the log's motion: its integral comes back to the positions' change
    steps = np.trapezoid(case.reference, case.log.t, axis=0)
    np.testing.assert_allclose(steps, case.log.q[-1] - case.log.q[0], rtol=0, atol=2e-3)
