"""Stability analysis (SPEC 9): workspace bounds, Theorems 1-6, the empirical region, the CLI.

Reference values are worked out here independently: the theorem formulas on
hand-picked numbers, the PUMA bounds from the closed forms of 3.5.1 over a
dense grid of c2 = cos q2, the Coriolis bound from a dense circle of unit x.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

import rovo
from rovo.analysis import stability as st
from rovo.analysis.bounds import model_bounds, sigma_bound, workspace_samples
from rovo.studies.region import empirical_region
from rovo.analysis.stability_study import check_inputs
from rovo.studies.region import analyse
from rovo.cli import app

runner = CliRunner()

# PUMA-560 2-DOF of 3.5.1, written out from SPEC 1.3
H0, H1, H2, IM1, IM2, F1, F2 = 2.08, 0.373, 0.336, 4.71, 0.83, 27.6, 4.54
C2 = np.linspace(-1.0, 1.0, 200001)
H11, H12, H22 = IM1 + H0 + 2 * H1 * C2, H2 + H1 * C2, IM2 + H2 + 0 * C2
COARSE = workspace_samples(2, points_per_joint=21)  # contains q2 = 0, ±π/2, ±π: exact for this family


def eig2(a, b, d):
    """Eigenvalues of [[a, b], [b, d]]."""
    mid, rad = (a + d) / 2, np.sqrt(((a - d) / 2) ** 2 + b**2)
    return mid - rad, mid + rad


# -- the theorem formulas on a case worked by hand ----------------------------------------

HAND = dict(sigma=10.0, m_f=2.0, m_c=0.5)


def test_theorem1_and_4_by_hand():
    r = st.theorem1(**HAND, m_l=1.0, m_u=4.0, m_v=2.0, beta=0.1)
    # condition sigma > 0.5*2 + 0.1 - 2; radius (1/0.5) sqrt(1/4) (10 + 2 - 1 - 0.1)
    assert r.condition_holds and r.sigma_required == pytest.approx(-0.9)
    assert r.radius == pytest.approx(10.9)
    r4 = st.theorem4(**HAND, p_l=0.5, p_u=4.0, m_v=2.0, beta=0.1)
    assert r4.radius == pytest.approx(math.sqrt(1 / 8) * ((10 + 2 - 0.1) / 0.5 - 2))
    fails = st.theorem1(sigma=0.5, m_f=0.0, m_c=0.5, m_l=1.0, m_u=4.0, m_v=2.0, beta=0.1)
    assert not fails.condition_holds and fails.radius == 0.0 and fails.margin == pytest.approx(0.5 - 1.1)


def test_theorems_2_3_6_by_hand():
    r2 = st.theorem2(**HAND, p_l=1.0, p_u=12.0, kd=6.0, beta=0.1)
    # k_d^2 / (4 (k_d + m_f)) = 36/32; sqrt(p_l / (3 p_u)) = 1/6
    assert r2.sigma_required == pytest.approx(36 / 32 - 2 + 0.1)
    assert r2.radius == pytest.approx(2 * (12 - 36 / 32) / 6)
    r3 = st.theorem3(**HAND, p_l=1.0, p_u=12.0, kd=6.0, m_d=2.0, beta=0.1)
    # m_c m_d = 1; (6 + 1)^2 / 32
    assert r3.sigma_required == pytest.approx(1 + 49 / 32 + 0.1 - 2)
    assert r3.radius == pytest.approx(2 * (12 - 1 - 49 / 32) / 6)
    r6 = st.theorem6(**HAND, p_l=1.0, p_u=8.0, kb=6.0, m_x=1.0, m_d=2.0)
    # (6 + 1 + 1)^2 / 32 = 2; bracket 10 + 2 - 2 - 1 = 9; sqrt(1/16) / 0.5 = 0.5
    assert r6.condition_holds and r6.radius == pytest.approx(4.5)


def test_unequal_kd_generalisation():
    base = dict(**HAND, p_l=1.0, p_u=12.0, beta=0.1)
    assert st.theorem2(**base, kd=[6.0, 6.0]) == st.theorem2(**base, kd=6.0)
    # with no extra coupling the diagonal case is the printed formula at max(kd) (k^2/(k+m) increases in k)
    assert st.theorem2(**base, kd=[3.0, 6.0]).radius == pytest.approx(st.theorem2(**base, kd=6.0).radius)
    r3 = st.theorem3(**base, kd=[3.0, 6.0], m_d=2.0)
    kappa, rho = max(3 / math.sqrt(5), 6 / math.sqrt(8)), math.sqrt(5)
    assert r3.constants["coupling"] == pytest.approx((kappa + 1 / rho) ** 2 / 4)
    assert r3.radius < st.theorem3(**base, kd=6.0, m_d=2.0).radius


def test_theorem5_constants_derived_and_printed():
    args = dict(m_c=0.5, m_u=4.0, m_f=2.0, m_d=2.0, kd=6.0)
    d = st.theorem5_constants(**args)
    assert (d["a"], d["b"], d["c"]) == pytest.approx((1 / 128, 0.5 * 11 / 16 + 1, 121 / 32 + 1))
    p = st.theorem5_constants(**args, which="printed")
    assert (p["a"], p["b"], p["c"]) == pytest.approx((1 / 32, 12.5 / 8 + 1, 46 / 8 + 1))
    # the derived a r^2 + b r + c is the second minor of (B.7) with Sigma = 2r and |q~| = r
    for m_c, m_u, m_f, m_d, kd in [(0.5, 4.0, 2.0, 2.0, 6.0), (1.7, 0.3, 0.0, 5.0, 2.0), (0.02, 9.0, 4.0, 0.1, 50.0)]:
        k = st.theorem5_constants(m_c=m_c, m_u=m_u, m_f=m_f, m_d=m_d, kd=kd)
        for r in (0.0, 0.3, 2.0, 17.0):
            ell = kd + m_u + m_c * (m_d + r)
            minor = m_c * m_d + m_c * 2 * r + ell**2 / (4 * (kd + m_f))
            assert k["a"] * r**2 + k["b"] * r + k["c"] == pytest.approx(minor)
    r5 = st.theorem5(sigma=10.0, m_f=2.0, m_c=0.5, m_u=4.0, p_l=0.5, p_u=12.0, kd=6.0, m_d=2.0, beta=0.1)
    a, b, c = d["a"], d["b"], d["c"]
    root = (math.sqrt(4 * a * (10 + 2 - 0.1) + b**2 - 4 * a * c) - b) / (2 * a)
    assert r5.condition_holds and r5.radius == pytest.approx(math.sqrt(0.5 / 12) * root)
    # (4.14a) only makes the roots real: it can hold with an empty ball
    empty = st.theorem5(sigma=1.0, m_f=2.0, m_c=0.5, m_u=4.0, p_l=0.5, p_u=12.0, kd=6.0, m_d=2.0, beta=0.1)
    assert empty.condition_holds and empty.radius == 0.0 and "4.14a" in empty.notes[0]


# -- bounds against closed forms -----------------------------------------------------------


def test_servo_constants_and_global_region():
    res = analyse("servo", 1, 7.0, vmax=1.0)
    assert (res.bounds.m_l, res.bounds.m_u, res.bounds.m_c, res.bounds.m_f) == pytest.approx((1.166, 1.166, 0.0, 4.54))
    assert res.sigma == pytest.approx(7 * 1.166)
    assert res.condition_holds and res.radius == math.inf
    res2 = analyse("servo", 2, 7.0, 10.0, 3.0)
    assert (res2.result.p_l, res2.result.p_u) == pytest.approx((1.166, 10.0))
    assert res2.to_json()["radius"] is None and res2.to_json()["global_region"] is True


def test_puma_bounds_closed_form():
    b = model_bounds(rovo.models.load("puma560-2dof"))
    lo, hi = eig2(H11, H12, H22)
    assert b.m_l == pytest.approx(lo.min(), rel=1e-9) and b.m_u == pytest.approx(hi.max(), rel=1e-9)
    th = np.linspace(0.0, np.pi, 100001)
    x1, x2 = np.cos(th), np.sin(th)
    M = np.stack((np.stack((-x2, -(x1 + x2)), -1), np.stack((x1, 0 * x1), -1)), -2)
    m_c = H1 * 1.0 * np.linalg.norm(M, ord=2, axis=(-2, -1)).max()  # max |s2| = 1
    assert b.m_c == pytest.approx(m_c, rel=1e-7)
    assert b.m_f == pytest.approx(F2)


def test_sigma_diagonal_K_closed_form():
    model = rovo.models.load("puma560-2dof")
    for k1, k2 in [(20.0, 5.0), (2.0, 1.5), (100.0, 100.0)]:
        lam = k1 * H11 + k2 * H22 - np.sqrt((k1 * H11 - k2 * H22) ** 2 + ((k1 + k2) * H12) ** 2)
        assert sigma_bound(model, [k1, k2]) == pytest.approx(lam.min() / 2, rel=1e-9)
    assert sigma_bound(model, [30.0, 30.0]) == pytest.approx(30 * eig2(H11, H12, H22)[0].min(), rel=1e-9)


def test_condition_flips_as_K_grows():
    holds, radii = [], []
    for k in (1.0, 2.0, 5.0, 10.0, 20.0, 50.0):
        r = analyse("puma560-2dof", 2, k, 500.0, 75.0, q=COARSE)
        holds.append(r.condition_holds)
        radii.append(r.radius)
    assert holds[0] is False and holds[-1] is True
    first = holds.index(True)
    assert all(holds[first:]) and not any(holds[:first])
    assert radii == sorted(radii)


def test_analyse_policies_and_errors():
    with pytest.raises(ValueError, match="k_d I"):
        analyse("puma560-2dof", 2, 20.0, 500.0, [75.0, 35.0], unequal_kd="error", q=COARSE)
    r = analyse("puma560-2dof", 2, 20.0, 500.0, [75.0, 35.0], q=COARSE)
    assert r.kd_scalar is False and any("not k_d*I" in n for n in r.result.notes)
    with pytest.raises(ValueError, match="theorem 6 needs Cartesian bounds.*no kinematics"):
        analyse("puma560-2dof", 6, 20.0, 500.0, 50.0, vmax=0.3)
    with pytest.raises(ValueError, match="vmax"):
        analyse("puma560-2dof", 3, 20.0, 500.0, 75.0)
    with pytest.raises(ValueError, match="theorem 6 needs --Kp and --Kd and --vmax"):  # named as the caller names them
        check_inputs(rovo.models.load("puma560-3dof-planar"), 6, 1.0, labels={"Kp": "--Kp", "Kd": "--Kd", "vmax": "--vmax"})
    with pytest.raises(ValueError, match="Kp must be positive"):  # checked even where the theorem does not use it
        analyse("servo", 1, 7.0, -1.0, vmax=1.0)
    tracking = analyse("puma560-2dof", 5, [2.0, 1.5], [1000.0, 300.0], [120.0, 120.0], vmax=2.0, q=COARSE)
    assert tracking.condition_holds and tracking.radius == 0.0  # (4.14a) holds, the ball is empty
    json.dumps(tracking.to_json(), allow_nan=False)


# -- Theorem 6: Cartesian bounds of the planar 3-DOF PUMA ----------------------------------

ARM3 = rovo.models.load("puma560-3dof-planar")
Q3 = workspace_samples(3, points_per_joint=9)  # 45° steps


def _sphere(n_points=4000):
    """Near-uniform unit vectors in R^3 (Fibonacci sphere), half of them enough by symmetry but keep all."""
    i = np.arange(n_points) + 0.5
    z = 1 - 2 * i / n_points
    phi = np.pi * (1 + 5**0.5) * i
    r = np.sqrt(1 - z**2)
    return np.stack((r * np.cos(phi), r * np.sin(phi), z), -1)


@pytest.mark.slow
def test_cartesian_bounds_against_direct_computation():
    from rovo.analysis.bounds import cartesian_bounds, nonsingular_samples

    K = np.array([2.0, 3.0, 5.0])
    b = cartesian_bounds(ARM3, K, Q3)
    # the singularity filter is |sin q2| >= 0.3 for this arm (det J = a1 a2 sin q2)
    keep = np.abs(np.sin(Q3[:, 1])) >= 0.3 - 1e-12
    assert np.array_equal(nonsingular_samples(ARM3, Q3), Q3[keep])
    q = Q3[keep]
    assert b.n_samples == len(q)
    Hx_eig, Fx_min, sig, jinv = [], [], [], []
    for qi in q:
        J, H = ARM3.jacobian(qi), ARM3.H(qi)
        Ji = np.linalg.solve(J, np.eye(3))
        Hx = Ji.T @ H @ Ji
        Hx_eig.append(np.linalg.eigvalsh(Hx))
        Fx_min.append(np.linalg.eigvalsh(Ji.T @ np.diag([27.4, 4.54, 5.0]) @ Ji)[0])
        sig.append(np.linalg.eigvalsh(Ji.T @ (np.diag(K) @ H + H @ np.diag(K)) @ Ji)[0] / 2)
        jinv.append(np.linalg.svd(Ji, compute_uv=False)[0])
    Hx_eig = np.array(Hx_eig)
    assert b.m_l == pytest.approx(Hx_eig[:, 0].min(), rel=1e-10)
    assert b.m_u == pytest.approx(Hx_eig[:, -1].max(), rel=1e-10)
    assert b.m_f == pytest.approx(min(Fx_min), rel=1e-10)
    assert b.sigma == pytest.approx(min(sig), rel=1e-10)
    assert b.j_inv_max == pytest.approx(max(jinv), rel=1e-10)
    # Property 7 and the Jdot bound by brute force over a dense sphere of unit Cartesian velocities u
    u = _sphere()
    m_c, m_j, m_xd = 0.0, 0.0, 0.0
    for qi, top, ji in zip(q, Hx_eig[:, -1], jinv):
        J = ARM3.jacobian(qi)
        Ji = np.linalg.inv(J)
        v = np.linalg.solve(J, u.T).T  # joint velocities J^-1 u
        qq = np.broadcast_to(qi, v.shape)
        c = np.linalg.norm(Ji.T @ ARM3.C(qq, v) @ Ji, ord=2, axis=(-2, -1)).max()
        jd = np.linalg.norm(ARM3.jacobian_dot(qq, v), ord=2, axis=(-2, -1)).max()
        m_c, m_j, m_xd = max(m_c, c), max(m_j, jd), max(m_xd, top * ji * jd)
    # the power method finds the maximum; the sphere gets within its resolution below it
    assert m_c <= b.m_c * (1 + 1e-9) and m_c == pytest.approx(b.m_c, rel=2e-3)
    assert m_j <= b.m_jdot * (1 + 1e-9) and m_j == pytest.approx(b.m_jdot, rel=2e-3)
    assert m_xd <= b.m_xd * (1 + 1e-9) and m_xd == pytest.approx(b.m_xd, rel=2e-3)
    with pytest.raises(ValueError, match="kinematics"):
        nonsingular_samples(rovo.models.load("puma560-2dof"), COARSE)


def test_analyse_theorem6_uses_cartesian_bounds():
    from rovo.analysis.bounds import cartesian_bounds

    K, G, B, m_d = [2.0, 2.0, 2.0], [500.0, 500.0, 100.0], [50.0, 50.0, 20.0], 0.314
    r = analyse(ARM3, 6, K, G, B, vmax=m_d, q=Q3)
    cb = cartesian_bounds(ARM3, K, Q3)
    assert r.cartesian == cb and r.sigma == cb.sigma and r.bounds.m_u == cb.m_u
    p_l, p_u = min(cb.m_l, 100.0), max(cb.m_u, 500.0)
    direct = st.theorem6(sigma=cb.sigma, m_f=cb.m_f, m_c=cb.m_c, p_l=p_l, p_u=p_u, kb=B, m_x=cb.m_xd * m_d, m_d=m_d)
    assert r.result.radius == direct.radius and r.result.margin == pytest.approx(direct.margin)
    assert r.result.p_l == p_l and r.result.p_u == p_u
    assert not r.condition_holds and r.radius == 0.0  # the chapter-5 gains: sigma = 2 m_l is far too small
    # a fast observer with light damping and a set point (m_d = 0, so m_x = 0): the ball is not empty
    ok = analyse(ARM3, 6, 200.0, 50.0, 1.0, vmax=0.0, q=Q3)
    cb = ok.cartesian
    bracket = cb.sigma + cb.m_f - 1.0 / (4 * (1.0 + cb.m_f))
    assert ok.condition_holds and ok.radius == pytest.approx(
        math.sqrt(min(cb.m_l, 50.0) / (2 * max(cb.m_u, 50.0))) * bracket / cb.m_c)
    json.dumps(ok.to_json(), allow_nan=False)


@pytest.mark.slow
def test_cli_theorem6_json():
    args = ["stability", "--model", "puma560-3dof-planar", "--theorem", "6", "--K", "2,2,2", "--Kp", "500,500,100",
            "--Kd", "50,50,20", "--vmax", "0.314", "--json"]
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    p = json.loads(res.stdout)
    assert p["theorem"] == 6 and p["Kp"] == [500.0, 500.0, 100.0] and p["Kd"] == [50.0, 50.0, 20.0]
    cart = p["cartesian"]
    assert p["m_u"] == cart["m_u"] and p["sigma"] == cart["sigma"] and cart["min_det_ratio"] == 0.3
    assert p["p_u"] == pytest.approx(max(cart["m_u"], 500.0)) and p["p_l"] == pytest.approx(min(cart["m_l"], 100.0))
    assert p["constants"]["m_x"] == pytest.approx(cart["m_xd"] * 0.314)
    assert p["condition_holds"] is False and p["radius"] == 0.0
    table = runner.invoke(app, args[:-1])
    assert table.exit_code == 0 and "H_x" in table.output and "FAILS" in table.output


# -- the empirical region ------------------------------------------------------------------

FAST = dict(directions=4, dt=2e-3, r_max=200.0, rounds=1, points=4)


def test_empirical_radius_exceeds_analytic_theorem1():
    res = analyse("puma560-2dof", 1, [20.0, 20.0], vmax=2.0, q=COARSE, empirical=True,
                     empirical_options=dict(FAST, horizon=1.0))
    assert res.condition_holds and 0 < res.radius < res.empirical_radius
    assert res.empirical.max_speed == pytest.approx(2.0, rel=1e-2)  # the trajectory respects m_v
    assert res.conservatism == pytest.approx(res.empirical_radius / res.radius)


def test_empirical_radius_exceeds_analytic_theorem3():
    kd = 2 * math.sqrt(500)
    res = analyse("puma560-2dof", 3, 100.0, 500.0, kd, vmax=2.0, q=COARSE, empirical=True,
                     empirical_options=dict(FAST, horizon=2.0))
    assert res.condition_holds and 0 < res.radius < res.empirical_radius


PAYLOAD = rovo.models.load("puma560-2dof-payload")


def test_adaptive_initial_errors_map_to_the_state():
    from rovo.studies.region import _setup

    setup = _setup(PAYLOAD, 5, 200.0, 100.0, 20.0, 0.5, [0.3, 1.0], [1.0, 0.0], np.pi)
    assert setup.dim == 7 and setup.a_true.tolist() == [1.25]
    e0 = np.array([[0.1, -0.2, 0.3, 0.4, 0.05, -0.06, 0.7]])  # (s, x~, q~, a~)
    q0, v0, vh0, a0 = setup.initial(e0)
    ref = setup.trajectory(np.zeros(1))
    q_err = q0 - ref.q[0]
    assert np.allclose(q_err, [0.05, -0.06])
    assert np.allclose(v0 - ref.v[0] + q_err, [0.1, -0.2])  # s = qdot~ + q~
    assert np.allclose(v0 - vh0, [0.3, 0.4]) and np.allclose(a0, [[1.95]])
    obs4 = _setup(PAYLOAD, 4, 20.0, None, None, 2.0, [0.3, 1.0], [1.0, 0.0], np.pi)
    q0, v0, vh0, a0 = obs4.initial(np.array([[0.1, -0.2, -0.5]]))
    assert obs4.dim == 3 and np.allclose(v0 - vh0, [0.1, -0.2]) and np.allclose(a0, [[0.75]])
    with pytest.raises(ValueError, match="unknown parameters"):
        empirical_region(rovo.models.load("servo"), 4, 20.0, vmax=1.0)


@pytest.mark.slow
def test_empirical_radius_exceeds_analytic_theorem4():
    res = analyse(PAYLOAD, 4, [20.0, 20.0], vmax=2.0, q=COARSE, empirical=True,
                     empirical_options=dict(FAST, horizon=2.0))
    assert res.condition_holds and 0 < res.radius < res.empirical_radius
    assert res.empirical.max_speed == pytest.approx(2.0, rel=1e-2)


@pytest.mark.slow
def test_empirical_radius_exceeds_analytic_theorem5_with_projection():
    # Remark 2's box on a9 (that of 4.4) keeps H^ positive definite; without it one of these directions
    # diverges below the analytic radius (rovo.studies.region docstring)
    res = analyse(PAYLOAD, 5, 200.0, 100.0, 20.0, vmax=0.5, q=COARSE, empirical=True,
                     empirical_options=dict(FAST, horizon=8.0, projection=(0.0, 5.0)))
    assert res.condition_holds and 0 < res.radius < res.empirical_radius


def test_empirical_linear_servo_is_global_and_failures_are_found():
    reg = empirical_region(rovo.models.load("servo"), 1, 20.0, vmax=1.0, directions=3, dt=5e-3, horizon=1.0, r_max=50.0)
    assert reg.capped and reg.radius == pytest.approx(50.0)
    # too short a horizon for the slow tracking observer: nothing converges to 1 %
    slow = empirical_region(rovo.models.load("puma560-2dof"), 2, [2.0, 1.5], [1000.0, 300.0], [120.0, 30.0],
                            directions=2, dt=5e-3, horizon=0.1, r_max=1.0)
    assert slow.below_min and slow.radius == 0.0


# -- CLI -----------------------------------------------------------------------------------


def test_cli_json_fields():
    args = ["stability", "--model", "puma560-2dof", "--theorem", "3", "--K", "100,100", "--Kp", "500,500",
            "--Kd", "44.7,44.7", "--vmax", "2", "--json"]
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    payload = json.loads(res.stdout)
    for key in ("m_l", "m_u", "m_c", "m_f", "sigma", "condition_holds", "radius", "p_l", "p_u", "margin"):
        assert key in payload
    assert payload["condition_holds"] is True and payload["radius"] > 0
    assert payload["p_u"] == pytest.approx(500.0)


def test_cli_empirical_json_and_table():
    res = runner.invoke(app, ["stability", "--model", "servo", "--theorem", "1", "--K", "20", "--vmax", "1",
                              "--empirical", "--directions", "2", "--horizon", "0.5", "--dt", "0.005",
                              "--r-max", "10", "--json"])
    assert res.exit_code == 0, res.output
    payload = json.loads(res.stdout)
    assert payload["empirical_radius"] == pytest.approx(10.0) and payload["conservatism"] is None
    table = runner.invoke(app, ["stability", "--model", "puma560-2dof", "--theorem", "2", "--K", "20",
                                "--Kp", "500,300", "--Kd", "75,35"])
    assert table.exit_code == 0 and "sigma" in table.output and "not k_d*I" in table.output


@pytest.mark.parametrize(
    "args, message",
    [
        (["--model", "nope", "--theorem", "1", "--K", "1", "--vmax", "1"], "model"),
        (["--model", "servo", "--theorem", "7", "--K", "1"], "--theorem"),
        (["--model", "servo", "--theorem", "0", "--K", "1"], "--theorem"),
        (["--model", "puma560-2dof", "--theorem", "1", "--K", "1,2,3", "--vmax", "1"], "--K"),
        (["--model", "puma560-2dof", "--theorem", "2", "--K", "1", "--Kp", "1,1", "--Kd", "1,1,1"], "--Kd"),
        (["--model", "servo", "--theorem", "2", "--K", "1", "--Kp", "-1", "--Kd", "1"], "--Kp"),
        (["--model", "servo", "--theorem", "1", "--K", "0", "--vmax", "1"], "--K"),
        (["--model", "servo", "--theorem", "1", "--K", "1"], "--vmax"),
        (["--model", "puma560-2dof", "--theorem", "2", "--K", "1", "--Kp", "1", "--Kd", "1,2", "--strict-kd"], "k_d I"),
        (["--model", "servo", "--theorem", "6", "--K", "1"], "theorem 6 needs --Kp and --Kd and --vmax"),
        (["--model", "servo", "--theorem", "6", "--K", "1", "--Kp", "1", "--Kd", "1", "--vmax", "1"], "no kinematics"),
    ],
)
def test_cli_errors(args, message):
    res = runner.invoke(app, ["stability", *args])
    assert res.exit_code == 2
    assert res.stderr.startswith("error: ") and message in res.stderr and res.stderr.count("\n") == 1
