"""The native simulator against scipy and an independent numpy reference."""

import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import suspension as s
from suspension import delays, roads

K_S = np.array([[-26.1, 3888.6, -5262.0, -200.3]])  # (4.33), Chapter 4's state feedback


def bump_velocity(bump, t):
    """Ground velocity of the bump (3.41), computed here from its formula."""
    v = bump.speed_kmh / 3.6
    om = 2 * math.pi * v / bump.length
    t = np.asarray(t, float)
    inside = (t >= 0) & (t <= bump.length / v)
    return np.where(inside, 0.5 * bump.height * om * np.sin(om * t), 0.0)


def scipy_reference(ss, K, w_of_t, duration, dt, breakpoints):
    """solve_ivp (rtol 1e-10) of x' = (A + B K) x + B1 w(t), piecewise between breakpoints."""
    acl = ss.A + ss.B @ K
    edges = sorted({0.0, duration, *[b for b in breakpoints if 0 < b < duration]})
    t_all = np.arange(round(duration / dt) + 1) * dt
    x_all = np.zeros((len(t_all), ss.A.shape[0]))
    x0 = np.zeros(ss.A.shape[0])
    for a, b in zip(edges[:-1], edges[1:]):
        mask = (t_all >= a - 1e-12) & (t_all <= b + 1e-12)
        sol = solve_ivp(
            lambda t, x: acl @ x + ss.B1 @ w_of_t(t),
            (a, b),
            x0,
            method="DOP853",
            rtol=1e-10,
            atol=1e-13,
            t_eval=np.clip(t_all[mask], a, b),
        )
        x_all[mask] = sol.y.T
        x0 = sol.y[:, -1]
    z1 = x_all @ (ss.C1 + ss.D1 @ K).T
    return t_all, x_all, z1


def trapezoid_rms(y, dt, duration):
    return math.sqrt((np.sum(y**2) - 0.5 * (y[0] ** 2 + y[-1] ** 2)) * dt / duration)


@pytest.mark.parametrize("controller", ["passive", "state_feedback"])
def test_quarter_car_bump_matches_solve_ivp(controller):
    car, bump, duration, dt = s.QuarterCar(), roads.Bump(0.06, 5, 30), 3.0, 1e-3
    K = np.zeros((1, 4)) if controller == "passive" else K_S
    ctrl = s.Passive() if controller == "passive" else s.StateFeedback(K)
    res = s.simulate(car, ctrl, bump, duration, dt)
    ss = car.state_space()
    _, x_ref, z1_ref = scipy_reference(
        ss, K, lambda t: np.array([bump_velocity(bump, t)]), duration, dt, [bump.passage_time]
    )
    acc, acc_ref = res.z1[:, 0], z1_ref[:, 0]
    peak, peak_ref = res.peak()["body_acceleration"], np.max(np.abs(acc_ref))
    rms, rms_ref = res.rms()["body_acceleration"], trapezoid_rms(acc_ref, dt, duration)
    assert abs(peak / peak_ref - 1) < 1e-6
    assert abs(rms / rms_ref - 1) < 1e-6
    np.testing.assert_allclose(res.x, x_ref, atol=1e-7 * np.max(np.abs(x_ref)))
    assert np.max(np.abs(acc)) == peak


def test_half_car_bump_with_the_rear_axle_delayed_matches_solve_ivp():
    car, bump, duration, dt = s.HalfCar(), roads.Bump(0.1, 2, 10), 3.0, 1e-3
    lag = 2.8 / (10 / 3.6)
    res = s.simulate(car, s.Passive(), bump, duration, dt)
    ss = car.state_space()
    _, _, z1_ref = scipy_reference(
        ss,
        np.zeros((2, 8)),
        lambda t: np.array([bump_velocity(bump, t), bump_velocity(bump, t - lag)]),
        duration,
        dt,
        [bump.passage_time, lag, lag + bump.passage_time],
    )
    for i, name in enumerate(["heave_acceleration", "pitch_acceleration"]):
        assert abs(res.peak()[name] / np.max(np.abs(z1_ref[:, i])) - 1) < 1e-6
        assert abs(res.rms()[name] / trapezoid_rms(z1_ref[:, i], dt, duration) - 1) < 1e-6
    # the rear wheel sees the front profile a wheelbase later
    np.testing.assert_allclose(res.w[:, 1], bump_velocity(bump, res.t - lag), atol=1e-12)


def test_halving_dt_shows_fourth_order_convergence():
    car, bump, duration = s.QuarterCar(), roads.Bump(0.06, 5, 30), 2.4
    ss = car.state_space()
    _, _, z1_ref = scipy_reference(
        ss, K_S, lambda t: np.array([bump_velocity(bump, t)]), duration, 4e-3, [bump.passage_time]
    )
    errors = []
    for k, dt in enumerate([4e-3, 2e-3, 1e-3]):
        res = s.simulate(car, s.StateFeedback(K_S), bump, duration, dt, record_every=2**k)
        errors.append(np.max(np.abs(res.z1[:, 0] - z1_ref[:, 0])))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((orders > 3.7) & (orders < 4.4)), (errors, orders)


def numpy_reference(ss, K, w, duration, h, delay_of_t):
    """RK4 of x' = A x + B u(t - d(t)) + B1 w with u = K x, written independently: the applied
    force interpolates linearly between past commands on the grid and, within the current step,
    toward the stage's own command; nothing before t = 0."""
    n_steps = round(duration / h)
    x = np.zeros(ss.A.shape[0])
    t_grid, u_grid = [], []
    xs, z1s = [], []

    def applied(tau, t_stage, u_stage):
        if tau < 0:
            return np.zeros(K.shape[0])
        if tau >= t_grid[-1]:
            span = t_stage - t_grid[-1]
            frac = 0.0 if span <= 0 else min(max((tau - t_grid[-1]) / span, 0.0), 1.0)
            return u_grid[-1] + frac * (u_stage - u_grid[-1])
        return np.array([np.interp(tau, t_grid, np.array(u_grid)[:, i]) for i in range(K.shape[0])])

    def f(t, x, w_now, first=False):
        u = K @ x
        if first:
            t_grid.append(t)
            u_grid.append(u)
        ua = applied(t - delay_of_t(t), t, u)
        return ss.A @ x + ss.B @ ua + ss.B1 @ w_now, ua

    for k in range(n_steps):
        t = k * h
        w0, wm, w1 = w(t), w(t + h / 2), w(t + h)
        k1, ua = f(t, x, w0, first=True)
        xs.append(x.copy())
        z1s.append(ss.C1 @ x + ss.D1 @ ua)
        k2, _ = f(t + h / 2, x + h / 2 * k1, wm)
        k3, _ = f(t + h / 2, x + h / 2 * k2, wm)
        k4, _ = f(t + h, x + h * k3, w1)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return np.array(xs), np.array(z1s)


@pytest.mark.parametrize(
    "delay, delay_of_t",
    [
        (delays.Constant(0.02), lambda t: 20e-3),  # 20 whole steps of 1 ms
        (delays.Constant(3e-3), lambda t: 3e-3),
        (delays.Sinusoidal(1e-3, 4e-3, 1, absolute=True), lambda t: 1e-3 + 4e-3 * abs(math.sin(t))),
    ],
)
def test_delayed_loop_matches_an_independent_numpy_reference(delay, delay_of_t):
    car, bump, duration, dt = s.QuarterCar(), roads.Bump(0.06, 5, 30), 1.2, 1e-3
    res = s.simulate(car, s.StateFeedback(K_S), bump, duration, dt, delay=delay)
    x_ref, z1_ref = numpy_reference(
        car.state_space(),
        K_S,
        lambda t: np.array([bump_velocity(bump, t)]),
        duration,
        dt,
        delay_of_t,
    )
    scale = np.max(np.abs(z1_ref))
    assert np.max(np.abs(res.z1[:-1, 0] - z1_ref[:, 0])) < 1e-9 * scale
    assert np.max(np.abs(res.x[:-1] - x_ref)) < 1e-9 * np.max(np.abs(x_ref))
    plain = s.simulate(car, s.StateFeedback(K_S), bump, duration, dt)
    assert np.max(np.abs(plain.z1 - res.z1)) > 1e-4 * scale


def test_time_varying_masses_match_solve_ivp():
    car = s.QuarterCar(m_s=s.SinusoidalMass(973, 100), m_u=s.SinusoidalMass.cosine(114, 10))
    bump, duration, dt = roads.Bump(0.05, 5, 36), 2.0, 1e-3  # kinks on the grid
    res = s.simulate(car, s.StateFeedback(K_S), bump, duration, dt, stroke_limit=0.1)

    def rhs(t, x):
        ss = car.state_space(stroke_limit=0.1, t=t)
        return (ss.A + ss.B @ K_S) @ x + ss.B1[:, 0] * bump_velocity(bump, t)

    t_eval = res.t
    edges = [0.0, bump.passage_time, duration]
    x_ref = []
    x0 = np.zeros(4)
    for a, b in zip(edges[:-1], edges[1:]):
        te = t_eval[(t_eval >= a) & (t_eval < b)] if b < duration else t_eval[t_eval >= a]
        sol = solve_ivp(rhs, (a, b), x0, method="DOP853", rtol=1e-10, atol=1e-13, t_eval=te)
        x_ref.append(sol.y.T)
        x0 = solve_ivp(rhs, (a, b), x0, method="DOP853", rtol=1e-10, atol=1e-13).y[:, -1]
    x_ref = np.vstack(x_ref)
    np.testing.assert_allclose(res.x, x_ref, atol=1e-7 * np.max(np.abs(x_ref)))
    # C2's tyre row follows (m_s(t) + m_u(t)) g of Chapter 5
    t = res.t[700]
    ss = car.state_space(stroke_limit=0.1, t=t)
    np.testing.assert_allclose(res.z2[700], ss.C2 @ res.x[700], rtol=1e-12)


def test_saturation_limits_the_commanded_force():
    res = s.simulate(
        s.QuarterCar(), s.StateFeedback(K_S * 5, u_max=500), roads.Bump(0.06, 5, 30), 2.0
    )
    assert res.peak()["commanded_force"] == pytest.approx(500)
    report = res.constraints_ok(u_max=500)
    assert report.limits_kept == (max(res.peak("z2").values()) <= 1)
    assert report.clipped and not report  # kept by clipping: not the certified linear loop


def test_decimation_keeps_full_statistics():
    road = roads.RandomRoad(64e-6, 25, seed=5)
    full = s.simulate(s.QuarterCar(), s.Passive(), road, 10.0)
    thin = s.simulate(s.QuarterCar(), s.Passive(), road, 10.0, record_every=100)
    none = s.simulate(s.QuarterCar(), s.Passive(), road, 10.0, record_every=0)
    assert thin.t.shape == (101,) and none.t.shape == (0,)
    assert np.array_equal(thin.z1, full.z1[::100])
    assert full.rms() == thin.rms() == none.rms()
    assert full.peak() == none.peak()
    y = full.z1[:, 0]
    assert full.rms()["body_acceleration"] == pytest.approx(trapezoid_rms(y, 1e-3, 10.0), 1e-12)


def test_substeps_refine_on_the_same_output_grid():
    car, bump = s.QuarterCar(), roads.Bump(0.06, 5, 30)
    fine = s.simulate(car, s.StateFeedback(K_S), bump, 2.0, dt=1e-4)
    coarse = s.simulate(car, s.StateFeedback(K_S), bump, 2.0, dt=4e-3)
    sub = s.simulate(car, s.StateFeedback(K_S), bump, 2.0, dt=4e-3, substeps=8)
    assert sub.t.shape == coarse.t.shape
    e_coarse = np.max(np.abs(coarse.z1[:, 0] - fine.z1[::40, 0]))
    e_sub = np.max(np.abs(sub.z1[:, 0] - fine.z1[::40, 0]))
    assert e_sub < e_coarse / 100


def test_a_long_streaming_run_uses_constant_memory():
    """2 10^7 steps with statistics only stay under 100 MB resident (their trace would take
    1.6 GB: ten channels of 8 bytes a step)."""
    # VmHWM is the peak resident set of this process image (getrusage's ru_maxrss would carry
    # the forking parent's peak across exec)
    code = (
        "import suspension as s\n"
        "r = s.simulate(s.QuarterCar(), s.Passive(), s.roads.RandomRoad(64e-6, 25, 1),"
        " 2e4, 1e-3, record_every=0, method='exact')\n"
        "assert r.rms()['body_acceleration'] > 0\n"
        "print(next(l for l in open('/proc/self/status') if l.startswith('VmHWM')).split()[1])\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    rss_mb = int(out.stdout.strip()) / 1024
    assert rss_mb < 100, f"{rss_mb:.1f} MB"


def test_progress_callback_reports_steps():
    calls = []
    s.simulate(
        s.QuarterCar(),
        s.Passive(),
        roads.Bump(),
        300.0,
        record_every=0,
        progress=lambda done, total: calls.append((done, total)),
    )
    assert calls[-1] == (300_000, 300_000)
    assert len(calls) >= 2 and all(a[0] < b[0] for a, b in zip(calls, calls[1:]))


def test_an_unstable_loop_raises_simulation_error_naming_time_and_state():
    K = np.array([[0.0, 0.0, 5.0e4, 0.0]])
    with pytest.raises(s.SimulationError, match=r"diverged at t = .* state x\d") as info:
        s.simulate(s.QuarterCar(), s.StateFeedback(K), roads.Bump(0.06, 5, 30), 5.0)
    err = info.value
    assert 0 < err.time <= 5.0
    assert err.state_name in s.QuarterCar().state_names
    assert isinstance(err, RuntimeError)


@pytest.mark.parametrize("controller", ["passive", "state_feedback"])
def test_exact_discretisation_matches_solve_ivp_to_second_order(controller):
    """method='exact': the matrix exponential of the plant, the force and the bump held
    linearly over each step; against solve_ivp, the error falls fourfold per halved step."""
    car, bump, duration = s.QuarterCar(), roads.Bump(0.06, 5, 30), 3.0
    K = np.zeros((1, 4)) if controller == "passive" else K_S
    ctrl = s.Passive() if controller == "passive" else s.StateFeedback(K)
    ss = car.state_space()
    errors = []
    for dt in (2e-3, 1e-3, 5e-4):
        res = s.simulate(car, ctrl, bump, duration, dt, method="exact")
        _, x_ref, _ = scipy_reference(
            ss, K, lambda t: np.array([bump_velocity(bump, t)]), duration, dt, [bump.passage_time]
        )
        errors.append(np.max(np.abs(res.x - x_ref)) / np.max(np.abs(x_ref)))
    assert errors[1] < 1e-4
    for a, b in zip(errors, errors[1:]):
        assert 3.0 < a / b < 5.0, errors


def test_exact_discretisation_on_the_random_road_with_delay_agrees_with_rk4():
    """The Chapter 4 Monte Carlo setting (white noise held per 1 ms sample, 5 ms delay, u = K x):
    exact at 1 ms against RK4 at 0.25 ms on the same road, RMS within 0.1 %."""
    car = s.QuarterCar()
    road = roads.RandomRoad(64e-6, 36, seed=4)
    common = dict(delay=delays.Constant(5e-3), record_every=0)
    rk4 = s.simulate(car, s.StateFeedback(K_S), road, 20.0, 1e-3, substeps=4, **common)
    exact = s.simulate(car, s.StateFeedback(K_S), road, 20.0, 1e-3, method="exact", **common)
    for name, v in rk4.rms().items():
        assert exact.rms()[name] == pytest.approx(v, rel=1e-3), name


def test_exact_discretisation_names_what_it_cannot_do():
    varying = s.QuarterCar(m_s=s.SinusoidalMass(973, 100))
    with pytest.raises(s.SettingsError, match="method"):
        s.simulate(varying, None, roads.Bump(0.06, 5, 30), 1.0, method="exact")
    with pytest.raises(s.SettingsError, match="method: expected one of"):
        s.simulate(s.QuarterCar(), None, None, 1.0, method="euler")
