"""Q3, Table 10: why the model helps on joints 1-3 and not on the wrist: the torque the identified model does not
explain, seen as an acceleration error, vs what a kinematic filter must assume.

At the 250 Hz rows of the second half: e = tau_logged - ID(q_ref, v_ref, a_ref) (reference signals from the 5 kHz
positions, bw50), split into its in-band part (< 20 Hz: model error) and the rest (torque-measurement noise, aliased
current ripple), and mapped to accelerations with H^{-1}(q).  For a position-measuring filter that integrates an
acceleration with white error of spectral density S_a (rad^2/s^3), the steady-state velocity error is
sqrt(sqrt(2) * S_a^(3/4) * (sigma^2 dt)^(1/4))  (2-state continuous Kalman filter, R = sigma^2 dt):  the model-based
floor. A kinematic filter's acceleration is itself unknown: its effective S_a is the tuned white-jerk q_c integrated
(kalman-ca), which is what the measured kalman-ca error reflects.
"""
import numpy as np
from scipy import signal
from common import *
from est_common import *
from tx40_model import load_identified

m = load_identified()
for torque in ("sample", "avg"):
    idx = np.arange(0, len(_T), FACTOR)
    idx = idx[_T[idx] >= SPLIT_S]
    sos = signal.butter(4, 50.0, fs=FS, output="sos")
    qf = signal.sosfiltfilt(sos, _Q, axis=0)
    vf = np.gradient(qf, 1 / FS, axis=0)
    af = np.gradient(vf, 1 / FS, axis=0)
    q, v, a = qf[idx], vf[idx], af[idx]
    tau = _TAU[idx] if torque == "sample" else np.stack([_TAU[i - FACTOR:i].mean(0) if i >= FACTOR else _TAU[i] for i in idx])
    # 'avg': the torque the estimator uses at row i is the one held over [t_{i-1}, t_i): compare with ID at t_i - dt/2
    if torque == "avg":
        mid = idx - FACTOR // 2
        q, v, a = qf[mid], vf[mid], af[mid]
    e = tau - m.inverse_dynamics(q, v, a)
    Hinv = np.linalg.inv(m.H(q))
    ea = np.einsum("nij,nj->ni", Hinv, e)
    dt = FACTOR / FS
    lp = signal.butter(4, 20.0, fs=1 / dt, output="sos")
    e_in = signal.sosfiltfilt(lp, e, axis=0)
    ea_in = signal.sosfiltfilt(lp, ea, axis=0)
    print(f"torque = {torque}")
    print("  RMS torque residual (N m)          ", fmt(np.sqrt(np.mean(e ** 2, 0)), 3))
    print("     in-band < 20 Hz (model error)   ", fmt(np.sqrt(np.mean(e_in ** 2, 0)), 3))
    print("     above 20 Hz (noise/ripple)      ", fmt(np.sqrt(np.mean((e - e_in) ** 2, 0)), 3))
    print("  RMS acceleration error (rad/s^2)   ", fmt(np.sqrt(np.mean(ea ** 2, 0)), 2))
    print("     in-band                         ", fmt(np.sqrt(np.mean(ea_in ** 2, 0)), 2))
    # white-equivalent spectral density of the acceleration error (per-sample variance * dt)
    Sa = np.mean(ea ** 2, 0) * dt
    R = SIGMA ** 2 * dt
    floor = np.sqrt(np.sqrt(2) * Sa ** 0.75 * R ** 0.25)
    print("  model-based floor, white S_a (rad/s)", fmt(floor, 4))
    f, P = signal.welch(ea, fs=1 / dt, nperseg=256, axis=0)
    lowS = np.mean(P[f < 5], 0) / 2  # two-sided density near DC, what a slowly-varying error looks like
    floor_lf = np.sqrt(np.sqrt(2) * lowS ** 0.75 * R ** 0.25)
    print("  model-based floor, S_a at < 5 Hz   ", fmt(floor_lf, 4))
    print("  H(q) diagonal mean (kg m^2)        ", fmt(np.mean(np.diagonal(m.H(q), axis1=1, axis2=2), 0), 4))
