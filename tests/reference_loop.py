"""An independent reference of the closed loop for the tests: a fixed-step RK4 of plant and
controller state written in numpy, without the core, with the delayed force read from its own
history line."""

import math

import numpy as np


def bump_velocity(bump, t):
    v = bump.speed_kmh / 3.6
    om = 2 * math.pi * v / bump.length
    return 0.5 * bump.height * om * math.sin(om * t) if 0 <= t <= bump.length / v else 0.0


def reference(
    model,
    law,
    law_states,
    duration,
    dt,
    *,
    bump,
    delay=lambda t: 0.0,
    effectiveness=lambda t: 1.0,
    gamma=None,
    x0=None,
    stroke_limit=0.08,
    u_max=None,
    force_limit=None,
):
    """Fixed-step RK4 of plant + controller state, written independently of the core.

    law(t, x, xc, xc_delayed) -> (u, dxc). The applied force is m_a(t) times the command at
    t - d(t) (linear interpolation on the step grid, toward the stage command within the
    step, zero before t = 0); the law's delayed controller states come from the same line.
    With ``force_limit`` the force on the plant (applied + g(x)) saturates at +-force_limit.
    """
    n = len(model.state_names)
    n_u = len(model.input_names)
    lag = [offset / (bump.speed_kmh / 3.6) for _, offset in model.wheels]
    gamma = np.zeros((n_u, n)) if gamma is None else gamma
    grid_t, grid_line = [], []
    x = np.zeros(n) if x0 is None else np.array(x0, float)
    xc = law_states.copy()
    steps = round(duration / dt)
    out_x, out_xc, out_z1, out_u = [], [], [], []

    def line_at(tau, t_stage, line_stage):
        if tau < 0:
            return np.zeros_like(line_stage)
        if not grid_t or tau >= grid_t[-1]:
            if not grid_t:
                return line_stage
            span = t_stage - grid_t[-1]
            frac = 0.0 if span <= 0 else min(max((tau - grid_t[-1]) / span, 0.0), 1.0)
            return grid_line[-1] + frac * (line_stage - grid_line[-1])
        arr = np.array(grid_line)
        return np.array([np.interp(tau, grid_t, arr[:, i]) for i in range(arr.shape[1])])

    def f(t, x, xc):
        ss = model.state_space(stroke_limit=stroke_limit, t=t)
        u, _ = law(t, x, xc, None)
        if u_max is not None:
            u = np.clip(u, -u_max, u_max)
        line = np.concatenate([u, xc])
        delayed = line_at(t - delay(t), t, line)
        _, dxc = law(t, x, xc, delayed[n_u:])
        applied = effectiveness(t) * delayed[:n_u]
        plant_in = applied + gamma @ x
        if force_limit is not None:
            plant_in = np.clip(plant_in, -force_limit, force_limit)
        w = np.array([bump_velocity(bump, t - lg) for lg in lag])
        dx = ss.A @ x + ss.B @ plant_in + ss.B1 @ w
        z1 = ss.C1 @ x + ss.D1 @ plant_in
        return dx, dxc, line, z1, u

    for k in range(steps):
        t = k * dt
        d1, c1, line, z1, u = f(t, x, xc)
        out_x.append(x.copy())
        out_xc.append(xc.copy())
        out_z1.append(z1)
        out_u.append(u)
        grid_t.append(t)
        grid_line.append(line)
        d2, c2, *_ = f(t + dt / 2, x + dt / 2 * d1, xc + dt / 2 * c1)
        d3, c3, *_ = f(t + dt / 2, x + dt / 2 * d2, xc + dt / 2 * c2)
        d4, c4, *_ = f(t + dt, x + dt * d3, xc + dt * c3)
        x = x + dt / 6 * (d1 + 2 * d2 + 2 * d3 + d4)
        xc = xc + dt / 6 * (c1 + 2 * c2 + 2 * c3 + c4)
    return np.array(out_x), np.array(out_xc), np.array(out_z1), np.array(out_u)


def close(native, ref, rel=1e-9):
    scale = np.max(np.abs(ref))
    assert np.max(np.abs(native[: len(ref)] - ref)) <= rel * scale, (
        np.max(np.abs(native[: len(ref)] - ref)) / scale
    )
