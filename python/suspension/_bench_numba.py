"""The benchmark's numba contenders (``python -m suspension.bench``): the quarter car's closed
loop under a state feedback with the delay 1 + 4|sin t| ms, by RK4 (the delayed force read by
linear interpolation) and by the exact step, the road's normal samples and the delay's sine
drawn inside the loop, as the native core does. Imported only when numba is installed (the
``bench`` extra)."""

from __future__ import annotations

import math

import numba
import numpy as np


# written as a careful user would: scalar loops over preallocated buffers, no temporary
# arrays in the loop (numpy-style expressions allocate and run 5-20 x slower under numba)
@numba.njit(cache=False, fastmath=False)
def applied_into(t, u_stage, k, u_hist, dt, out):
    tau = t - (1e-3 + 4e-3 * abs(math.sin(t)))
    nu = out.shape[0]
    if tau < 0.0:
        for i in range(nu):
            out[i] = 0.0
        return
    j = int(tau / dt)
    if j >= k:
        span = t - k * dt
        frac = 0.0 if span <= 0.0 else min((tau - k * dt) / span, 1.0)
        for i in range(nu):
            out[i] = u_hist[k, i] + frac * (u_stage[i] - u_hist[k, i])
        return
    frac = tau / dt - j
    for i in range(nu):
        out[i] = u_hist[j, i] + frac * (u_hist[j + 1, i] - u_hist[j, i])


@numba.njit(cache=False)
def matvec_add(m, v, out):
    for r in range(m.shape[0]):
        acc = 0.0
        for c in range(m.shape[1]):
            acc += m[r, c] * v[c]
        out[r] += acc


@numba.njit(cache=False)
def deriv_into(a, b, b1, K, x, w, t, k, u_hist, dt, u, f, out):
    for i in range(u.shape[0]):
        u[i] = 0.0
    matvec_add(K, x, u)
    applied_into(t, u, k, u_hist, dt, f)
    for i in range(out.shape[0]):
        out[i] = 0.0
    matvec_add(a, x, out)
    matvec_add(b, f, out)
    matvec_add(b1, w, out)


@numba.njit(cache=False)
def rk4(a, b, b1, K, sigma, n_steps, dt, seed):
    np.random.seed(seed)
    n, nu, nw = a.shape[0], b.shape[1], b1.shape[1]
    x, xs = np.zeros(n), np.zeros(n)
    k1, k2, k3, k4 = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    u, f = np.zeros(nu), np.zeros(nu)
    u_hist = np.zeros((n_steps + 1, nu))
    w = np.zeros(nw)
    for k in range(n_steps):
        for i in range(nw):
            w[i] = sigma * np.random.standard_normal()
        t = k * dt
        deriv_into(a, b, b1, K, x, w, t, k, u_hist, dt, u, f, k1)
        for i in range(nu):
            u_hist[k, i] = u[i]
        for i in range(n):
            xs[i] = x[i] + 0.5 * dt * k1[i]
        deriv_into(a, b, b1, K, xs, w, t + 0.5 * dt, k, u_hist, dt, u, f, k2)
        for i in range(n):
            xs[i] = x[i] + 0.5 * dt * k2[i]
        deriv_into(a, b, b1, K, xs, w, t + 0.5 * dt, k, u_hist, dt, u, f, k3)
        for i in range(n):
            xs[i] = x[i] + dt * k3[i]
        deriv_into(a, b, b1, K, xs, w, t + dt, k, u_hist, dt, u, f, k4)
        for i in range(n):
            x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    return x


@numba.njit(cache=False)
def exact(phi, g0, g1, psi0, K, sigma, n_steps, dt, seed):
    np.random.seed(seed)
    n, nu, nw = phi.shape[0], g0.shape[1], psi0.shape[1]
    x, nxt = np.zeros(n), np.zeros(n)
    u, f0, f1 = np.zeros(nu), np.zeros(nu), np.zeros(nu)
    u_hist = np.zeros((n_steps + 1, nu))
    w = np.zeros(nw)
    for k in range(n_steps):
        for i in range(nw):
            w[i] = sigma * np.random.standard_normal()
        t = k * dt
        for i in range(nu):
            u[i] = 0.0
        matvec_add(K, x, u)
        for i in range(nu):
            u_hist[k, i] = u[i]
        applied_into(t, u, k, u_hist, dt, f0)
        applied_into(t + dt, u, k + 1, u_hist, dt, f1)  # d >= dt: from the history
        for i in range(nu):
            f1[i] -= f0[i]
        for i in range(n):
            nxt[i] = 0.0
        matvec_add(phi, x, nxt)
        matvec_add(g0, f0, nxt)
        matvec_add(g1, f1, nxt)
        matvec_add(psi0, w, nxt)
        for i in range(n):
            x[i] = nxt[i]
    return x
