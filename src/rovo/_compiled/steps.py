r"""The one definition of each per-joint estimator's sample step, and the loops that run it over a whole log.

Everything here is plain Python on floats and indexable buffers (lists in
a streaming class, NumPy arrays in a loop), and imports neither NumPy's
heavy parts nor numba. The same function objects are

* called, interpreted, by the streaming classes of
  :mod:`rovo.observers.scalar_stream` (one joint at a time, Python floats);
* compiled by :mod:`rovo._compiled.kernels` (``numba.njit``) together with
  the whole-log loops below (:func:`fd_log` ...), which run every joint and
  a batch of ``P`` parameter sets over a log in one call: ``out[i, j, p]``
  is the estimate of row *i*, joint *j*, set *p*;
* run interpreted by the same loops when numba is missing or disabled
  (:func:`rovo._compiled.kernels_module`).

Every step follows its estimator's module docstring (the equations are
there, with the thesis's numbers) operation by operation, so the batched
NumPy form, the streaming form and the compiled loop agree to rounding.
Conventions: ``dt`` is the sample's own period, the estimate reported is the
posterior velocity of the sample, the row 0 estimate is ``v0``.
"""

from __future__ import annotations

import math

import numpy as np


# ------------------------------------------------------------------------------------------------ the steps
def fd_step(q_f, q_prev, q, K_f, dt):
    r"""Filtered difference (3.11a, c): :math:`q_f(i) = q_f - \Delta K_f(q_f - q_n(i-1))`, :math:`\hat v = (q_f(i) - q_f)/\Delta`.

    Returns ``(q_f(i), q(i), v_hat)``.
    """
    q_f_new = q_f - dt * K_f * (q_f - q_prev)
    return q_f_new, q, (q_f_new - q_f) / dt


def kcv_step(x0, x1, p00, p01, p11, q, dt, q_c, R):
    r"""Constant-velocity Kalman filter, one sample: :math:`F = [[1, \Delta], [0, 1]]`, :math:`Q = q_c[[\Delta^3/3, \Delta^2/2], [\Delta^2/2, \Delta]]`.

    Predict :math:`x^- = Fx`, :math:`P^- = FPF^T + Q` (symmetrised), correct
    with :math:`S = P^-_{00} + R`, :math:`k = P^-_{:,0}/S`
    (:mod:`rovo.observers.kalman_kinematic`). Returns ``(x0, x1, p00, p01, p11)``.
    """
    y0 = x0 + dt * x1
    a00 = p00 + dt * p01
    a01 = p01 + dt * p11
    b00 = a00 + dt * a01 + q_c * ((1.0 / 3.0) * dt ** 3.0)
    b01 = a01 + q_c * ((1.0 / 2.0) * dt ** 2.0)
    b10 = p01 + dt * p11 + q_c * ((1.0 / 2.0) * dt ** 2.0)
    b11 = p11 + q_c * dt
    m00 = 0.5 * (b00 + b00)
    m01 = 0.5 * (b01 + b10)
    m11 = 0.5 * (b11 + b11)
    S = m00 + R
    g = (q - y0) / S
    return y0 + m00 * g, x1 + m01 * g, m00 - m00 * m00 / S, m01 - m01 * m00 / S, m11 - m01 * m01 / S


def _kca_predict(x0, x1, x2, p00, p01, p02, p11, p12, p22, dt, q_c):
    """``x^- = F x`` and the upper triangle of ``P^- = F P F^T + q_c Q`` (CA, symmetrised as the NumPy form does)."""
    f02 = 0.5 * dt ** 2.0
    y = (x0 + dt * x1 + f02 * x2, x1 + dt * x2, x2)
    a00 = p00 + dt * p01 + f02 * p02
    a01 = p01 + dt * p11 + f02 * p12
    a02 = p02 + dt * p12 + f02 * p22
    a10 = p01 + dt * p02
    a11 = p11 + dt * p12
    a12 = p12 + dt * p22
    b00 = a00 + dt * a01 + f02 * a02 + q_c * ((1.0 / 20.0) * dt ** 5.0)
    b01 = a01 + dt * a02 + q_c * ((1.0 / 8.0) * dt ** 4.0)
    b02 = a02 + q_c * ((1.0 / 6.0) * dt ** 3.0)
    b10 = a10 + dt * a11 + f02 * a12 + q_c * ((1.0 / 8.0) * dt ** 4.0)
    b11 = a11 + dt * a12 + q_c * ((1.0 / 3.0) * dt ** 3.0)
    b12 = a12 + q_c * ((1.0 / 2.0) * dt ** 2.0)
    b20 = p02 + dt * p12 + f02 * p22 + q_c * ((1.0 / 6.0) * dt ** 3.0)
    b21 = p12 + dt * p22 + q_c * ((1.0 / 2.0) * dt ** 2.0)
    b22 = p22 + q_c * dt
    m = (0.5 * (b00 + b00), 0.5 * (b01 + b10), 0.5 * (b02 + b20), 0.5 * (b11 + b11), 0.5 * (b12 + b21),
         0.5 * (b22 + b22))
    return y, m


def kca_step(x0, x1, x2, p00, p01, p02, p11, p12, p22, q, dt, q_c, R):
    r"""Constant-acceleration Kalman filter, one sample (:mod:`rovo.observers.kalman_kinematic`).

    :math:`F = [[1, \Delta, \Delta^2/2], [0, 1, \Delta], [0, 0, 1]]`, :math:`Q`
    the white-jerk matrix; the symmetric :math:`P` is carried as its six
    upper entries. Returns ``(x0, x1, x2, p00, p01, p02, p11, p12, p22)``.
    """
    y, m = _kca_predict(x0, x1, x2, p00, p01, p02, p11, p12, p22, dt, q_c)
    m00, m01, m02, m11, m12, m22 = m
    S = m00 + R
    g = (q - y[0]) / S
    return (y[0] + m00 * g, y[1] + m01 * g, y[2] + m02 * g, m00 - m00 * m00 / S, m01 - m01 * m00 / S,
            m02 - m02 * m00 / S, m11 - m01 * m01 / S, m12 - m01 * m02 / S, m22 - m02 * m02 / S)


def taylor_row(dt, m, out):
    r"""``out[d]`` :math:`= \Delta^d/d!`, :math:`d = 0..m`: the entries of :func:`~rovo.observers._kinematic.taylor_matrix`."""
    fact = 1.0
    for d in range(m + 1):
        if d > 0:
            fact *= d
        out[d] = (1.0 / fact) * dt ** float(d)


def levant_step(z, m, q, dt, gain, taylor):
    r"""Levant's differentiator of order ``m``, homogeneous discretisation, in place on ``z[0..m]``; returns :math:`z_1`.

    :math:`z^-_j = \sum_{k \ge j} \Delta^{k-j}/(k-j)!\,z_k`, :math:`\sigma = z^-_0 - q`,
    :math:`z_j = z^-_j - \Delta\,g_j |\sigma|^{(m-j)/(m+1)}\mathrm{sign}\,\sigma` with
    ``gain[j]`` :math:`= \tilde\lambda_{m-j}L^{(j+1)/(m+1)}` and ``taylor`` from
    :func:`taylor_row` (:mod:`rovo.observers.levant`).
    """
    for j in range(m + 1):  # ascending j: z_j^- uses the old z_k, k >= j, not yet overwritten
        acc = 0.0
        for k in range(j, m + 1):
            acc += taylor[k - j] * z[k]
        z[j] = acc
    sigma = z[0] - q
    root = abs(sigma) ** (1.0 / (m + 1))
    sgn = 1.0 if sigma > 0.0 else (-1.0 if sigma < 0.0 else 0.0)
    for j in range(m + 1):
        z[j] = z[j] - dt * gain[j] * root ** float(m - j) * sgn
    return z[1]


def high_gain_step(x, r, q_prev, q, dt, eps, scale, terms):
    r"""The high-gain observer of order ``r``, sampled exactly, in place on ``x[0..2r+1]`` (``x[r+1..]`` scratch); returns :math:`\hat v`.

    :math:`\Phi_{il} = e^{-\tau}\sum_k \tau^k (N_1^k/k!)_{il}\,\varepsilon^l/\varepsilon^i`,
    :math:`\tau = \Delta/\varepsilon`; :math:`x(i) = x_p - \Phi(x_p(i-1) - x)` with
    :math:`x_p = (q, \text{slope}, 0, \dots)` (:mod:`rovo.observers.high_gain`).
    ``scale[l]`` :math:`= \varepsilon^l`; ``terms`` flat, ``terms[(k (r+1) + i)(r+1) + l]`` :math:`= (N_1^k/k!)_{il}`.
    """
    size = r + 1
    slope = (q - q_prev) / dt
    for l in range(size):
        x[size + l] = -x[l]
    x[size] += q_prev
    x[size + 1] += slope
    tau = dt / eps
    e = math.exp(-tau)
    for i in range(size):
        acc = 0.0
        for l in range(size):
            s = 0.0
            power = 1.0  # tau^k by products (the NumPy form's pow: equal for k <= 2, within an ulp above)
            for k in range(size):
                s += power * terms[(k * size + i) * size + l]
                power *= tau
            acc += e * s * scale[l] / scale[i] * x[size + l]
        x[i] = -acc
    x[0] += q
    x[1] += slope
    return x[1]


def sg_weights(ages, count, degree, V, A, g, w):
    r"""Savitzky–Golay slope weights on ``ages[:count]`` into ``w[:count]``: :math:`\hat v = \sum_k w_k q_k`.

    Legendre basis on :math:`u = 1 - a/h`, :math:`h` half the oldest age,
    normal equations :math:`VV^T c = P'(1)` solved by Gaussian elimination with
    partial pivoting, :math:`w = c^T V/h` (:func:`rovo.observers.savitzky_golay.slope_weights`).
    ``V`` ``(≥ degree + 1, ≥ count)``, ``A`` ``(≥ d + 1, ≥ d + 1)``, ``g`` scratch.
    """
    half = 0.0
    for k in range(count):
        if ages[k] > half:
            half = ages[k]
    half = 0.5 * half
    d1 = degree + 1
    for k in range(count):
        u = 1.0 - ages[k] / half
        V[0][k] = 1.0
        V[1][k] = u
        for j in range(1, degree):
            V[j + 1][k] = ((2 * j + 1) * u * V[j][k] - j * V[j - 1][k]) / (j + 1)
    for a in range(d1):
        for b in range(d1):
            s = 0.0
            for k in range(count):
                s += V[a][k] * V[b][k]
            A[a][b] = s
        g[a] = a * (a + 1) / 2.0
    _solve(A, g, d1)
    for k in range(count):
        s = 0.0
        for a in range(d1):
            s += g[a] * V[a][k]
        w[k] = s / half


def _solve(A, g, d1):
    """Solve ``A c = g`` in place (``g`` becomes ``c``): Gaussian elimination with partial pivoting."""
    for col in range(d1):
        piv = col
        for r in range(col + 1, d1):
            if abs(A[r][col]) > abs(A[piv][col]):
                piv = r
        if piv != col:
            for c in range(d1):
                A[col][c], A[piv][c] = A[piv][c], A[col][c]
            g[col], g[piv] = g[piv], g[col]
        for r in range(col + 1, d1):
            f = A[r][col] / A[col][col]
            for c in range(col, d1):
                A[r][c] -= f * A[col][c]
            g[r] -= f * g[col]
    for r in range(d1 - 1, -1, -1):
        s = g[r]
        for c in range(r + 1, d1):
            s -= A[r][c] * g[c]
        g[r] = s / A[r][r]


# ------------------------------------------------------------------------------------------------ whole-log loops
# t (N,), q (N, n), parameters (n, P) per joint and set, v0 (n,), out (N, n, P): row 0 is v0.

def fd_log(t, q, K_f, v0, out):
    """The filtered difference over the log for every set of gains ``K_f`` ``(n, P)``; start :math:`q_f = q_0 - v_0/K_f`."""
    N, n = q.shape
    P = K_f.shape[1]
    qf = np.empty((n, P))
    qp = np.empty((n, P))
    for j in range(n):
        for p in range(P):
            qf[j, p] = q[0, j] - v0[j] / K_f[j, p]
            qp[j, p] = q[0, j]
            out[0, j, p] = v0[j]
    for i in range(1, N):
        dt = t[i] - t[i - 1]
        for j in range(n):
            for p in range(P):
                a, b, v = fd_step(qf[j, p], qp[j, p], q[i, j], K_f[j, p], dt)
                qf[j, p] = a
                qp[j, p] = b
                out[i, j, p] = v


def kcv_log(t, q, q_c, R, v0, p11, out):
    """The CV Kalman filter over the log for every ``q_c`` ``(n, P)``; start :math:`P = \\mathrm{diag}(R, p_{11})`."""
    N, n = q.shape
    P = q_c.shape[1]
    s = np.empty((5, n, P))
    for j in range(n):
        for p in range(P):
            s[0, j, p], s[1, j, p], s[2, j, p], s[3, j, p], s[4, j, p] = q[0, j], v0[j], R[j, p], 0.0, p11
            out[0, j, p] = v0[j]
    for i in range(1, N):
        dt = t[i] - t[i - 1]
        for j in range(n):
            for p in range(P):
                r = kcv_step(s[0, j, p], s[1, j, p], s[2, j, p], s[3, j, p], s[4, j, p], q[i, j], dt, q_c[j, p],
                             R[j, p])
                for k in range(5):
                    s[k, j, p] = r[k]
                out[i, j, p] = r[1]


def kca_log(t, q, q_c, R, v0, p11, p22, out):
    """The CA Kalman filter over the log for every ``q_c`` ``(n, P)``; start :math:`P = \\mathrm{diag}(R, p_{11}, p_{22})`."""
    N, n = q.shape
    P = q_c.shape[1]
    s = np.zeros((9, n, P))
    for j in range(n):
        for p in range(P):
            s[0, j, p], s[1, j, p], s[3, j, p], s[6, j, p], s[8, j, p] = q[0, j], v0[j], R[j, p], p11, p22
            out[0, j, p] = v0[j]
    for i in range(1, N):
        dt = t[i] - t[i - 1]
        for j in range(n):
            for p in range(P):
                r = kca_step(s[0, j, p], s[1, j, p], s[2, j, p], s[3, j, p], s[4, j, p], s[5, j, p], s[6, j, p],
                             s[7, j, p], s[8, j, p], q[i, j], dt, q_c[j, p], R[j, p])
                for k in range(9):
                    s[k, j, p] = r[k]
                out[i, j, p] = r[1]


def _start_chain(z, q, v0, out):
    """A chain of integrators ``z`` ``(n, P, k)`` at rest but for ``(q_0, v_0)``; row 0 of ``out`` is ``v0``."""
    n, P = z.shape[0], z.shape[1]
    for j in range(n):
        for p in range(P):
            z[j, p, 0] = q[0, j]
            z[j, p, 1] = v0[j]
            out[0, j, p] = v0[j]


def levant_log(t, q, m, gain, v0, out):
    """Levant's differentiator of order ``m`` over the log; ``gain`` ``(n, P, m + 1)`` (:func:`levant_step`)."""
    N, n = q.shape
    P = gain.shape[1]
    z = np.zeros((n, P, m + 1))
    tay = np.empty(m + 1)
    _start_chain(z, q, v0, out)
    for i in range(1, N):
        dt = t[i] - t[i - 1]
        taylor_row(dt, m, tay)
        for j in range(n):
            for p in range(P):
                out[i, j, p] = levant_step(z[j, p], m, q[i, j], dt, gain[j, p], tay)


def high_gain_log(t, q, r, eps, scale, terms, v0, out):
    """The high-gain observer of order ``r`` over the log; ``eps`` ``(n, P)``, ``scale`` ``(n, P, r + 1)``, ``terms`` flat."""
    N, n = q.shape
    P = eps.shape[1]
    size = r + 1
    x = np.zeros((n, P, 2 * size))
    _start_chain(x, q, v0, out)
    for i in range(1, N):
        dt = t[i] - t[i - 1]
        for j in range(n):
            for p in range(P):
                out[i, j, p] = high_gain_step(x[j, p], r, q[i - 1, j], q[i, j], dt, eps[j, p], scale[j, p], terms)


def sg_log(t, q, windows, degrees, v0, out):
    """Savitzky–Golay over the log for candidates ``(windows[c], degrees[c])``, shared by the joints; out ``(N, n, C)``.

    Per candidate a ring buffer filled from slot 0 (as the estimator's state); the degree is lowered to
    ``count - 1`` while the buffer fills.
    """
    N, n = q.shape
    C = windows.shape[0]
    wmax = 1
    for c in range(C):
        wmax = max(wmax, windows[c])
    buf = np.zeros((C, wmax, n))
    ages = np.zeros((C, wmax))
    V = np.empty((8, wmax))
    A = np.empty((8, 8))
    g = np.empty(8)
    w = np.empty(wmax)
    for c in range(C):
        for j in range(n):
            buf[c, 0, j] = q[0, j]
            out[0, j, c] = v0[j]
    for c in range(C):
        size = windows[c]
        head = 0
        for i in range(1, N):
            dt = t[i] - t[i - 1]
            head = (head + 1) % size
            count = min(i + 1, size)
            for k in range(size):
                ages[c, k] += dt
            ages[c, head] = 0.0
            for j in range(n):
                buf[c, head, j] = q[i, j]
            sg_weights(ages[c], count, min(degrees[c], count - 1), V, A, g, w)
            for j in range(n):
                s = 0.0
                for k in range(count):
                    s += buf[c, k, j] * w[k]
                out[i, j, c] = s


def score_rows(out, v_ref, rows, ms):
    """``ms[j, p]`` = mean over the rows where ``rows`` is true of ``(out[i, j, p] - v_ref[i, j])^2``; not finite: inf."""
    N, n, P = out.shape
    count = 0
    for j in range(n):
        for p in range(P):
            ms[j, p] = 0.0
    for i in range(N):
        if rows[i]:
            count += 1
            for j in range(n):
                r = v_ref[i, j]
                for p in range(P):
                    d = out[i, j, p] - r
                    ms[j, p] += d * d
    for j in range(n):
        for p in range(P):
            ms[j, p] = ms[j, p] / max(count, 1) if math.isfinite(ms[j, p]) else math.inf


#: The loops :mod:`rovo._compiled.kernels` compiles, by name.
LOOPS = ("fd_log", "kcv_log", "kca_log", "levant_log", "high_gain_log", "sg_log", "score_rows")
#: The steps the loops call (compiled as callees).
STEPS = ("fd_step", "kcv_step", "_kca_predict", "kca_step", "taylor_row", "levant_step", "high_gain_step",
         "sg_weights", "_solve", "_start_chain")
