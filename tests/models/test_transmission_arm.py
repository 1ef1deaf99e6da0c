"""The transmission file and the arm driven through it: checked against closed forms, finite differences and model properties."""

from __future__ import annotations

import json

import numpy as np
import pytest

import rovo
import rovo.datasets
from rovo.models.transmission import Transmission, load_transmission
from rovo.models.transmission_arm import TransmissionArm, bodies_from_urdf

RNG = np.random.default_rng(3)


@pytest.fixture(scope="module")
def tx40():
    tr = load_transmission(rovo.datasets.path("staubli-tx40", "transmission"))
    links = bodies_from_urdf(rovo.datasets.path("staubli-tx40", "urdf"))
    return TransmissionArm(links, tr, rotor_inertia=[0.6, 0.5, 0.09, 0.03, 0.03, 0.01], viscous=[8, 5, 2, 1, 1.3, 0.6],
                           coulomb=[6, 8, 6, 2.5, 2.6, 2.4], offset=[0.3, 1, 0.5, -0.2, 0, 0.1], coulomb_velocity=0.05)


def _states(n, count=4):
    return RNG.uniform(-1.5, 1.5, (count, n)), RNG.uniform(-2, 2, (count, n)), RNG.uniform(-5, 5, (count, n))


def test_the_shipped_transmission_is_the_datasets_conventions():
    tr = load_transmission(rovo.datasets.path("staubli-tx40", "transmission"))
    R = np.diag([32.0, 32, 45, -48, 45, 32])
    R[5, 4] = 32.0  # motor 6 also turns with joint 5 (0-based [5, 4])
    np.testing.assert_array_equal(tr.R, R)
    np.testing.assert_allclose(tr.offsets, [0, -np.pi / 2, np.pi / 2, 0, 0, 0], rtol=0, atol=1e-15)
    # joint-equivalent motor velocities: motor 6 sees qd5 + qd6, motor 4 turns the other way
    expected = np.eye(6)
    expected[3, 3] = -1.0
    expected[5, 4] = 1.0
    np.testing.assert_array_equal(tr.T, expected)


def test_positions_round_trip_and_power_is_conserved():
    tr = load_transmission(rovo.datasets.path("staubli-tx40", "transmission"))
    q = RNG.normal(size=(5, 6))
    np.testing.assert_allclose(tr.joint_positions(tr.motor_positions(q)), q, rtol=0, atol=1e-12)
    # tau = R^T tau_m: the joints' power equals the motors' for any velocity
    tau_m, qd = RNG.normal(size=(5, 6)), RNG.normal(size=(5, 6))
    qd_m = qd @ tr.R.T
    np.testing.assert_allclose(np.sum(tr.joint_torques(tau_m) * qd, axis=1), np.sum(tau_m * qd_m, axis=1), rtol=1e-12)


@pytest.mark.parametrize("doc, key", [
    ({"ratios": [1, 0]}, "ratios[1]"),
    ({"ratios": [1, "2"]}, "ratios[1]"),
    ({"ratios": [1, 2], "couplings": [{"motor": 3, "joint": 1, "ratio": 1}]}, "couplings[0].motor"),
    ({"ratios": [1, 2], "couplings": [{"motor": 1, "joint": 1, "ratio": 1}]}, "couplings[0]"),
    ({"ratios": [1, 2], "couplings": [{"motor": 1, "joint": 2}]}, "couplings[0]"),
    ({"ratios": [1, 1], "couplings": [{"motor": 1, "joint": 2, "ratio": 1}, {"motor": 2, "joint": 1, "ratio": 1}]}, "invertible"),
    ({"ratios": [1, 2], "offsets": [0]}, "offsets"),
    ({"ratios": [1, 2], "gear": 3}, "'gear'"),
    ({"couplings": []}, "'ratios'"),
])
def test_a_bad_transmission_file_is_refused_naming_the_key(tmp_path, doc, key):
    path = tmp_path / "t.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(ValueError, match=str(path)) as info:
        load_transmission(path)
    assert key in str(info.value)


def test_non_finite_numbers_are_refused(tmp_path):
    path = tmp_path / "t.json"
    path.write_text('{"ratios": [1, NaN]}')
    with pytest.raises(ValueError, match=r"ratios\[1\] must be a finite number"):
        load_transmission(path)


def test_the_file_round_trips():
    tr = load_transmission(rovo.datasets.path("staubli-tx40", "transmission"))
    again = Transmission.from_json(json.loads(json.dumps(tr.to_json())))
    np.testing.assert_array_equal(again.R, tr.R)
    np.testing.assert_array_equal(again.offsets, tr.offsets)
    assert again.joints == tr.joints


def test_rotor_inertia_is_reflected_through_the_coupling(tx40):
    q = _states(6, 1)[0][0]
    added = tx40.H(q) - tx40.nominal.H(q)
    Ia = tx40.rotor_inertia
    # motor 6 turns with qd5 + qd6: its inertia sits on H55, H56, H65 and H66 (0-based 4, 5)
    expected = np.diag(Ia).astype(float)
    expected[4, 4] += Ia[5]
    expected[4, 5] = expected[5, 4] = Ia[5]
    np.testing.assert_allclose(added, expected, rtol=0, atol=1e-12)
    assert np.linalg.eigvalsh(tx40.H(q))[0] > 0


def test_the_regressor_is_the_inverse_dynamics(tx40):
    q, v, a = _states(6)
    np.testing.assert_allclose(tx40.regressor(q, v, a) @ tx40.theta, tx40.inverse_dynamics(q, v, a), rtol=1e-9, atol=1e-9)


def test_forward_dynamics_inverts_the_inverse_dynamics(tx40):
    q, v, a = _states(6)
    np.testing.assert_allclose(tx40.fdyn(q, v, tx40.inverse_dynamics(q, v, a)), a, rtol=1e-8, atol=1e-8)
    e = np.full(6, 0.2)
    tau = tx40.inverse_dynamics(q, v, a) + a * e  # (H + E) a + bias
    np.testing.assert_allclose(tx40.fdyn_damped(q, v, tau, e), a, rtol=1e-8, atol=1e-8)


def test_hdot_minus_2c_is_skew_symmetric(tx40):
    q, v, _ = _states(6, 1)
    q, v = q[0], v[0]
    h = 1e-6
    Hdot = (tx40.H(q + h * v) - tx40.H(q - h * v)) / (2 * h)
    M = Hdot - 2 * tx40.C(q, v)
    np.testing.assert_allclose(M + M.T, 0, atol=1e-6)


@pytest.mark.parametrize("arm_name", ["tx40", "planar"])
def test_forward_dynamics_derivatives_match_finite_differences(tx40, arm_name):
    if arm_name == "tx40":
        arm = tx40
    else:
        planar = rovo.models.load("puma560-2dof")
        arm = TransmissionArm(planar, Transmission(np.array([[10.0, 0.0], [-10.0, 20.0]])), rotor_inertia=[0.2, 0.1],
                              viscous=[1.0, 2.0], coulomb=[0.5, 0.3], offset=[0.1, -0.1], coulomb_velocity=0.2)
    n = arm.n_dof
    q, v, a = (x[0] for x in _states(n, 1))
    tau, e = arm.inverse_dynamics(q, v, a), np.full(n, 0.05)
    _, dq, dv, dtau = arm.fdyn_damped_derivatives_point(q, v, tau, e)
    h = 1e-6
    for J, which in ((dq, 0), (dv, 1), (dtau, 2)):
        numeric = np.empty((n, n))
        for j in range(n):
            step = np.zeros(n)
            step[j] = h
            args_p, args_m = [q, v, tau], [q, v, tau]
            args_p[which], args_m[which] = args_p[which] + step, args_m[which] - step
            numeric[:, j] = (arm.fdyn_damped(*args_p, e) - arm.fdyn_damped(*args_m, e)) / (2 * h)
        np.testing.assert_allclose(J, numeric, rtol=1e-5, atol=1e-5 * max(1.0, np.abs(numeric).max()))
    batched = arm.fdyn_derivatives(np.stack([q, q]), np.stack([v, v]), np.stack([tau, tau]))
    assert batched[0].shape == (2, n, n)


def test_the_diagonal_friction_slope_bounds_the_coupled_friction(tx40):
    v = _states(6, 3)[1]
    S = tx40.drive_friction_jacobian(v)
    slope = tx40.friction_slope(v)
    # Gershgorin: every eigenvalue of S lies below the largest row sum the slope carries
    for k in range(3):
        assert np.max(np.linalg.eigvalsh(S[k])) <= np.max(slope[k]) + 1e-12
        assert np.all(slope[k] >= np.diag(S[k]) - 1e-12)
    H = tx40.H(tx40.q_reference)
    rate = np.max(np.abs(np.linalg.eigvals(np.linalg.solve(H, tx40.drive_friction_jacobian(np.zeros(6))))))
    assert tx40.damping_rate == pytest.approx(rate, rel=1e-12)


def test_with_theta_round_trips_and_negative_drive_parameters_are_refused(tx40):
    again = tx40.with_theta(tx40.theta)
    np.testing.assert_array_equal(again.theta, tx40.theta)
    assert set(again.drive_names) <= set(again.param_names)
    assert "motor6.rotor_inertia" in again.nonnegative and "joint_1.offset" not in again.nonnegative
    with pytest.raises(ValueError, match="viscous"):
        TransmissionArm(tx40.nominal, tx40.transmission, viscous=[-1, 0, 0, 0, 0, 0])
    with pytest.raises(ValueError, match="joints"):
        TransmissionArm(rovo.models.load("puma560-2dof"), tx40.transmission)
