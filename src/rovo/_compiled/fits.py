r"""The truth-free reference's forward fits as loops (compiled by :mod:`rovo._compiled.kernels`).

Per row *i*: the rows :math:`i+1 .. i+m` usable with :math:`0 < t_k - t_i \le H`,
:math:`x = (t_k - t_i)/H`, the least-squares polynomial of degree *d* in
*x*, and the weights of its slope at :math:`x = 0`, row 1 of
:math:`(X^TX)^{-1}X^T` over :math:`H` (:mod:`rovo.tuning.truth_free`);
rows with fewer than :math:`d + 3` samples or whose samples do not reach
:math:`0.8H` get NaN. :math:`O(Nmd^2)` loops in place of the NumPy form's
``(N, m, d + 1)`` arrays, ``einsum`` and batched inverse (which
:mod:`rovo.tuning.truth_free` keeps for the interpreter, where these loops
would be slow); the normal equations are solved by elimination with
partial pivoting (:func:`rovo._compiled.steps._solve`).
"""

from __future__ import annotations

import math

import numpy as np

from rovo._compiled.steps import _solve


def forward_weights(t, usable, horizon, degree, m, idx, w):
    """Rows ``idx`` ``(N, m)`` and weights ``w`` ``(N, m)`` of the forward slope fit at every row (module docstring)."""
    N = t.shape[0]
    d1 = degree + 1
    A = np.empty((d1, d1))
    z = np.empty(d1)
    X = np.empty((m, d1))
    for i in range(N):
        count = 0
        reach = 0.0
        for a in range(d1):
            for b in range(d1):
                A[a, b] = 0.0
        for k in range(m):
            j = i + k + 1
            jj = j if j < N else N - 1
            idx[i, k] = jj
            tau = t[jj] - t[i]
            ok = j < N and usable[jj] and tau > 0.0 and tau <= horizon
            x = tau / horizon if ok else 0.0
            p = 1.0
            for a in range(d1):
                X[k, a] = p if ok else 0.0
                p *= x
            if ok:
                count += 1
                reach = max(reach, x)
                for a in range(d1):
                    for b in range(d1):
                        A[a, b] += X[k, a] * X[k, b]
        if count < degree + 3 or reach < 0.8:
            for k in range(m):
                w[i, k] = math.nan
            continue
        for a in range(d1):
            z[a] = 1.0 if a == 1 else 0.0
        _solve(A, z, d1)
        for k in range(m):
            s = 0.0
            for a in range(d1):
                s += z[a] * X[k, a]
            w[i, k] = s / horizon


def apply_weights(w, idx, Y, out):
    r"""``out[i, j]`` = :math:`\sum_k` ``w[i, k] Y[idx[i, k], j]`` (a row of NaN weights gives NaN)."""
    N, m = w.shape
    n = Y.shape[1]
    for i in range(N):
        for j in range(n):
            out[i, j] = 0.0
        for k in range(m):
            wk = w[i, k]
            r = idx[i, k]
            for j in range(n):
                out[i, j] += wk * Y[r, j]


def weight_stats(w, pw, rows, good, both):
    r"""Mean over the good rows of :math:`\sum w^2` and over the rows good for both of :math:`\sum (w - w')^2`.

    ``pw`` may be narrower or wider than ``w`` (the weights beyond a fit's
    width are 0). ``good``/``both`` (bool ``(N,)``) are written: scored rows
    with finite weights (for ``w``, and for ``w`` and ``pw``).
    """
    N, m = w.shape
    mp = pw.shape[1]
    s1 = 0.0
    c1 = 0
    s2 = 0.0
    c2 = 0
    for i in range(N):
        good[i] = rows[i] and math.isfinite(w[i, 0])  # a row's weights are NaN whole or not at all
        both[i] = good[i] and math.isfinite(pw[i, 0])
        if good[i]:
            a = 0.0
            for k in range(m):
                a += w[i, k] * w[i, k]
            s1 += a
            c1 += 1
        if both[i]:
            b = 0.0
            for k in range(max(m, mp)):
                d = (w[i, k] if k < m else 0.0) - (pw[i, k] if k < mp else 0.0)
                b += d * d
            s2 += b
            c2 += 1
    return s1 / max(c1, 1), s2 / max(c2, 1)


def torque_motion(H, F, t, tau, x, u):
    r"""Integrate :math:`H(q)\dot u + F u = \tau` from rest along the rows: implicit Euler in ``u``, trapezoidal in ``x``.

    :math:`(H_{i-1} + \Delta F)u_i = H_{i-1}u_{i-1} + \Delta\tau_{i-1}` (:func:`rovo.tuning.truth_free._torque_motion`);
    ``x`` and ``u`` ``(N, n)`` are written.
    """
    N, n = u.shape
    A = np.empty((n, n))
    g = np.empty(n)
    for j in range(n):
        x[0, j] = 0.0
        u[0, j] = 0.0
    for i in range(1, N):
        d = t[i] - t[i - 1]
        for a in range(n):
            s = 0.0
            for b in range(n):
                A[a, b] = H[i - 1, a, b] + d * F[a, b]
                s += H[i - 1, a, b] * u[i - 1, b]
            g[a] = s + d * tau[i - 1, a]
        _solve(A, g, n)
        for j in range(n):
            u[i, j] = g[j]
            x[i, j] = x[i - 1, j] + 0.5 * d * (u[i - 1, j] + g[j])


#: The loops :mod:`rovo._compiled.kernels` compiles, by name.
LOOPS = ("forward_weights", "apply_weights", "weight_stats", "torque_motion")
