"""The benchmark's numba contenders (``python -m suspension.bench``), written lean, as a skilled
numba user would write the run of ``simulate(..., record_every=0)``: one jitted loop per
method over preallocated arrays, scalar loops (no temporary arrays: numpy-style expressions
allocate and run 5-20 x slower under numba), the road's normal samples and the delay
1 + 4|sin t| ms evaluated inside the loop (at each stage; a step's end at (k + 1) dt, the
next step's start, as the native run takes it), the delayed command
read from a per-step history by linear interpolation, and the statistics the native run
returns accumulated in the loop: for every channel of the sample (x, z1 = C1 x + D1 f,
z2 = C2 x + D2 w, the command u, the applied force f, the road input w) the trapezoidal
integrals of y and y^2 and the peak of |y| with its time.

Three methods: ``rk4`` (the native RK4: the road held over the step, the force delayed at each
stage), ``exact`` (the native exact step: the force held linearly between its delayed values
at the step's ends, the road held) and ``zoh`` (the cheaper zero-order hold a user might write
instead: x+ = Phi x + Gamma f(t) + Psi w). Imported only when numba is installed (the
``bench`` extra).
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(inline="always")
def delay_s(t):
    """The benchmark's delay, s."""
    return 1e-3 + 4e-3 * abs(math.sin(t))


@numba.njit(inline="always")
def applied(t, u_now, k, u_hist, dt, i):
    """Input i of the force applied at t in step k: the command of t - d(t), interpolated in
    the history (or between the step's start and ``u_now`` when t - d(t) lies inside it)."""
    tau = t - delay_s(t)
    if tau < 0.0:
        return 0.0
    j = int(tau / dt)
    if j >= k:
        span = t - k * dt
        frac = 0.0 if span <= 0.0 else min((tau - k * dt) / span, 1.0)
        return u_hist[k, i] + frac * (u_now - u_hist[k, i])
    frac = tau / dt - j
    return u_hist[j, i] + frac * (u_hist[j + 1, i] - u_hist[j, i])


@numba.njit(inline="always")
def matvec(m, v, out):
    """out = m v."""
    for r in range(m.shape[0]):
        acc = 0.0
        for c in range(m.shape[1]):
            acc += m[r, c] * v[c]
        out[r] = acc


@numba.njit(inline="always")
def record(x, f, u, w, out, y, stats, j, dt, trace):
    """Accumulates sample j: y = (x, C1 x + D1 f, C2 x + D2 w, u, f, w) into ``stats`` (rows
    integral of y^2, integral of y, peak, peak time) and, unless None, row j of ``trace``;
    ``out`` holds (C1, D1, C2, D2)."""
    c1, d1, c2, d2 = out
    n, nz1, nz2, nu = x.shape[0], c1.shape[0], c2.shape[0], u.shape[0]
    p = 0
    for i in range(n):
        y[p + i] = x[i]
    p += n
    for r in range(nz1):
        acc = 0.0
        for c in range(n):
            acc += c1[r, c] * x[c]
        for c in range(nu):
            acc += d1[r, c] * f[c]
        y[p + r] = acc
    p += nz1
    for r in range(nz2):
        acc = 0.0
        for c in range(n):
            acc += c2[r, c] * x[c]
        for c in range(w.shape[0]):
            acc += d2[r, c] * w[c]
        y[p + r] = acc
    p += nz2
    for i in range(nu):
        y[p + i] = u[i]
        y[p + nu + i] = f[i]
    p += 2 * nu
    for i in range(w.shape[0]):
        y[p + i] = w[i]
    accumulate(y, stats, j * dt, dt)
    if trace is not None:
        trace[j, :] = y


@numba.njit(inline="always")
def accumulate(y, stats, t, dt):
    """Sums of y^2 dt and y dt, and the peak of |y| with its time."""
    for c in range(y.shape[0]):
        v = y[c]
        stats[0, c] += v * v * dt
        stats[1, c] += v * dt
        if abs(v) > stats[2, c]:
            stats[2, c] = abs(v)
            stats[3, c] = t


@numba.njit(inline="always")
def trapezoid(first, last, stats, dt):
    """Half weight at both ends: the rectangle sums become the trapezoidal rule."""
    for c in range(first.shape[0]):
        stats[0, c] -= 0.5 * dt * (first[c] * first[c] + last[c] * last[c])
        stats[1, c] -= 0.5 * dt * (first[c] + last[c])


@numba.njit(inline="always")
def sample_buffers(n, nu, nw, out):
    """(y, first, stats): the current and the first sample (x, z1, z2, u, f, w) and the
    statistics (4 x channels), zeroed; ``out`` holds (C1, D1, C2, D2)."""
    width = n + out[0].shape[0] + out[2].shape[0] + 2 * nu + nw
    return np.zeros(width), np.zeros(width), np.zeros((4, width))


@numba.njit(inline="always")
def draw(w, sigma):
    """The road's white-noise samples of one step."""
    for i in range(w.shape[0]):
        w[i] = sigma * np.random.standard_normal()


def _rk4(a, b, b1, K, out, sigma, x0, n_steps, dt, seed, trace):
    """The RK4 run; returns the statistics (4 x channels), and fills ``trace`` (steps + 1 x
    channels) unless it is None."""
    np.random.seed(seed)
    n, nu, nw = a.shape[0], b.shape[1], b1.shape[1]
    x, xs, acc, kk = x0.copy(), np.zeros(n), np.zeros(n), np.zeros(n)
    u, f, w = np.zeros(nu), np.zeros(nu), np.zeros(nw)
    u_hist = np.zeros((n_steps + 2, nu))
    y, first, stats = sample_buffers(n, nu, nw, out)
    for k in range(n_steps + 1):
        t = k * dt
        draw(w, sigma)
        for s in range(4):
            h = 0.0 if s == 0 else (dt if s == 3 else 0.5 * dt)
            for i in range(n):
                xs[i] = x[i] + h * kk[i]
            ts = (k + 1) * dt if s == 3 else t + h  # the step's end: the next step's start
            for r in range(nu):
                v = 0.0
                for c in range(n):
                    v += K[r, c] * xs[c]
                u[r] = v
            for r in range(nu):
                f[r] = applied(ts, u[r], k, u_hist, dt, r)
            if s == 0:
                for r in range(nu):
                    u_hist[k, r] = u[r]
                record(x, f, u, w, out, y, stats, k, dt, trace)
                if k == 0:
                    first[:] = y
                if k == n_steps:
                    break
            for r in range(n):
                v = 0.0
                for c in range(n):
                    v += a[r, c] * xs[c]
                for c in range(nu):
                    v += b[r, c] * f[c]
                for c in range(nw):
                    v += b1[r, c] * w[c]
                kk[r] = v
            weight = 2.0 if s == 1 or s == 2 else 1.0
            for i in range(n):
                acc[i] = weight * kk[i] if s == 0 else acc[i] + weight * kk[i]
        for i in range(n):
            x[i] += dt / 6.0 * acc[i]
    trapezoid(first, y, stats, dt)
    return stats


def _exact(phi, g0, g1, psi0, K, out, sigma, x0, n_steps, dt, seed, trace):
    """The exact step with the force held linearly over the step; ``g1 = None`` gives the
    zero-order hold. Returns the statistics (4 x channels), and fills ``trace`` (steps + 1 x
    channels) unless it is None."""
    np.random.seed(seed)
    n, nu, nw = phi.shape[0], g0.shape[1], psi0.shape[1]
    x, nxt = x0.copy(), np.zeros(n)
    u, f0, f1, w = np.zeros(nu), np.zeros(nu), np.zeros(nu), np.zeros(nw)
    u_hist = np.zeros((n_steps + 2, nu))
    y, first, stats = sample_buffers(n, nu, nw, out)
    for k in range(n_steps + 1):
        t = k * dt
        draw(w, sigma)
        matvec(K, x, u)
        u_hist[k, :] = u
        for i in range(nu):
            f0[i] = applied(t, u[i], k, u_hist, dt, i)
        record(x, f0, u, w, out, y, stats, k, dt, trace)
        if k == 0:
            first[:] = y
        if k == n_steps:
            break
        if g1 is not None:
            for i in range(nu):  # d >= dt: the step's end reads the history
                f1[i] = applied((k + 1) * dt, u[i], k + 1, u_hist, dt, i) - f0[i]
        for r in range(n):
            acc = 0.0
            for c in range(n):
                acc += phi[r, c] * x[c]
            for c in range(nu):
                acc += g0[r, c] * f0[c]
                if g1 is not None:
                    acc += g1[r, c] * f1[c]
            for c in range(nw):
                acc += psi0[r, c] * w[c]
            nxt[r] = acc
        x[:] = nxt
    trapezoid(first, y, stats, dt)
    return stats


FLAGS = {
    "ieee": {"error_model": "numpy"},
    "fastmath": {"error_model": "numpy", "fastmath": True},
}
"""The compilations: IEEE arithmetic (the native core's), and LLVM's fast-math flags
(reassociation, FMA contraction: what a user after speed adds, at the cost of the bits)."""

rk4 = {name: numba.njit(**flags)(_rk4) for name, flags in FLAGS.items()}
"""The RK4 contender under each of :data:`FLAGS`."""

exact = {name: numba.njit(**flags)(_exact) for name, flags in FLAGS.items()}
"""The exact-step contender under each of :data:`FLAGS` (``g1=None``: the zero-order hold)."""
