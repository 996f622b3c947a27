"""The native controller laws against independent numpy implementations of the same closed
loops, the Markov fault chain against its generator, and the fuzzy memberships."""

import math

import numpy as np
import pytest
from scipy.signal import place_poles

import suspension as s
from suspension import delays, roads
from suspension import thesis as T
from suspension.controllers import TABLE_5_1, TABLE_6_1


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
):
    """Fixed-step RK4 of plant + controller state, written independently of the core.

    law(t, x, xc, xc_delayed) -> (u, dxc). The applied force is m_a(t) times the command at
    t - d(t) (linear interpolation on the step grid, toward the stage command within the
    step, zero before t = 0); the law's delayed controller states come from the same line.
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


def memberships(m, lo, hi):
    """Sector memberships of Chapter 5 / 6 for xi = 1/m in [1/hi, 1/lo]."""
    hat, check = 1 / lo, 1 / hi
    m1 = (1 / m - check) / (hat - check)
    return m1, 1 - m1


def weights(masses, ranges, rules):
    mems = [memberships(m, *r) for m, r in zip(masses, ranges)]
    return np.array([np.prod([mems[p][which] for p, which in enumerate(rule)]) for rule in rules])


# ------------------------------------------------------------------ output feedback (3.46)


def test_delayed_output_feedback_matches_numpy():
    """A stabilising full-order observer-based controller with a delayed controller state."""
    car = s.QuarterCar()
    ss = car.state_space(stroke_limit=0.035)
    C = np.array([[1.0, 1.0, 1.0, 0.0]])
    K = T.K_4_33
    L = place_poles(ss.A.T, C.T, [-20.0, -25.0, -30.0, -35.0]).gain_matrix.T  # observer gain
    Ac = ss.A + ss.B @ K - L @ C - 0.2 * np.eye(4)
    Acd = 0.2 * np.eye(4)
    ctrl = s.OutputFeedback(Ac, Acd, L, K, C, u_max=2000)
    bump = roads.Bump(0.06, 5, 25)
    delay = delays.Sinusoidal(5e-3, 5e-3, 20)  # Section 5.5's 5 + 5 sin(t/50), t in ms
    res = s.simulate(car, ctrl, bump, 1.0, delay=delay, stroke_limit=0.035)

    def law(t, x, xc, xc_delayed):
        u = K @ xc
        dxc = None if xc_delayed is None else Ac @ xc + Acd @ xc_delayed + L @ (C @ x)
        return u, dxc

    x, xc, z1, u = reference(
        car,
        law,
        np.zeros(4),
        1.0,
        1e-3,
        bump=bump,
        delay=lambda t: 5e-3 + 5e-3 * math.sin(20 * t),
        stroke_limit=0.035,
        u_max=2000,
    )
    close(res.x, x)
    close(res.xc, xc)
    close(res.z1, z1)
    assert res.xc.shape == (1001, 4)
    # without Acd and delay: the delay-free controller (3.58)
    free = s.simulate(car, s.OutputFeedback(Ac + Acd, None, L, K, C), bump, 1.0)
    x2, _, _, _ = reference(
        car,
        lambda t, x, xc, d: (K @ xc, (Ac + Acd) @ xc + L @ (C @ x)),
        np.zeros(4),
        1.0,
        1e-3,
        bump=bump,
    )
    close(free.x, x2)


# ------------------------------------------------------------ Markov faults, Chapter 4


def test_mode_feedback_with_markov_faults_matches_numpy():
    car = s.QuarterCar()
    faults = s.MarkovFaults(
        T.GENERATOR_4_4, T.MODES_4_35, initial_mode=0, seed=5, effectiveness=0.25
    )
    ctrl = s.ModeFeedback(T.K_4_35, u_max=1500)
    bump = roads.Bump(0.06, 5, 30)
    res = s.simulate(car, ctrl, bump, 2.0, faults=faults)
    times, modes = faults.sample_path(2.0)

    def mode_at(t):
        return int(modes[np.searchsorted(times, t, side="right") - 1])

    def m_a(t):
        lo, hi = T.MODES_4_35[mode_at(t)]
        return lo + 0.25 * (hi - lo)

    def law(t, x, xc, _):
        return T.K_4_35[mode_at(t)] @ x, np.zeros(0)

    x, _, z1, u = reference(
        car, law, np.zeros(0), 2.0, 1e-3, bump=bump, effectiveness=m_a, u_max=1500
    )
    close(res.x, x)
    close(res.z1, z1)
    assert len(times) > 3  # the path switched modes during the run
    np.testing.assert_array_equal(res.mode[:-1], [mode_at(t) for t in res.t[:-1]])
    np.testing.assert_allclose(res.effectiveness[:-1], [m_a(t) for t in res.t[:-1]])
    np.testing.assert_allclose(res.u_applied[:, 0], res.effectiveness * res.u[:, 0])


def test_markov_chain_statistics_follow_the_generator():
    gen = T.GENERATOR_4_4
    faults = s.MarkovFaults(gen, T.MODES_4_35, initial_mode=0, seed=123)
    times, modes = faults.sample_path(50000.0)
    durations = np.diff(times)
    sojourn_modes = modes[:-1]
    for i in range(3):
        d = durations[sojourn_modes == i]
        rate = -gen[i, i]
        se = (1 / rate) / math.sqrt(len(d))
        assert abs(d.mean() - 1 / rate) < 3 * se
        nxt = modes[1:][sojourn_modes == i]
        for j in range(3):
            if j == i:
                assert not np.any(nxt == j)
                continue
            p = gen[i, j] / rate
            freq = np.mean(nxt == j)
            assert abs(freq - p) < 3 * math.sqrt(p * (1 - p) / len(nxt))
    # occupation fractions against the stationary distribution
    occupation = np.array([durations[sojourn_modes == i].sum() for i in range(3)]) / times[-1]
    np.testing.assert_allclose(occupation, faults.stationary_distribution(), atol=0.01)


@pytest.mark.parametrize(
    "generator, message",
    [
        ([[-1.0, 1.0], [-0.5, 0.5]], "negative"),
        ([[-1.0, 2.0], [1.0, -1.0]], "sums to"),
        ([[-1.0, 1.0, 0.0], [1.0, -1.0, 0.0]], "square"),
    ],
)
def test_non_generators_are_rejected(generator, message):
    with pytest.raises(s.ControllerError, match=f"^generator: .*{message}"):
        s.MarkovFaults(np.array(generator), ((0.1, 0.9),) * len(generator))


def test_bad_fault_specs():
    bump = roads.Bump()
    with pytest.raises(s.ControllerError, match="^modes: mode 0"):
        s.simulate(
            s.QuarterCar(),
            s.Passive(),
            bump,
            1.0,
            faults=s.MarkovFaults(np.zeros((1, 1)), ((0.6, 0.4),)),
        )
    with pytest.raises(s.ControllerError, match="^modes: mode 0"):
        s.simulate(
            s.QuarterCar(),
            s.Passive(),
            bump,
            1.0,
            faults=s.MarkovFaults(np.zeros((1, 1)), ((-0.1, 0.4),)),
        )
    with pytest.raises(s.ControllerError, match="^modes: expected one"):
        s.simulate(
            s.QuarterCar(),
            s.Passive(),
            bump,
            1.0,
            faults=s.MarkovFaults(T.GENERATOR_4_4, ((0.1, 0.4),)),
        )
    with pytest.raises(s.ControllerError, match="^faults"):
        s.simulate(s.QuarterCar(), s.ModeFeedback(T.K_4_35), bump, 1.0)
    with pytest.raises(s.ControllerError, match="^gains: expected one gain per fault mode"):
        s.simulate(
            s.QuarterCar(),
            s.ModeFeedback(T.K_4_35[:2]),
            bump,
            1.0,
            faults=s.MarkovFaults(T.GENERATOR_4_4, T.MODES_4_35),
        )
    with pytest.raises(s.ControllerError, match="^initial_mode"):
        s.simulate(
            s.QuarterCar(),
            s.Passive(),
            bump,
            1.0,
            faults=s.MarkovFaults(T.GENERATOR_4_4, T.MODES_4_35, initial_mode=3),
        )
    with pytest.raises(s.ControllerError, match="^effectiveness"):
        s.MarkovFaults(T.GENERATOR_4_4, T.MODES_4_35, effectiveness="often")._spec()


def test_uniform_effectiveness_stays_in_each_mode_and_is_seeded():
    faults = s.MarkovFaults(T.GENERATOR_4_4, T.MODES_4_35, seed=2, effectiveness="uniform")
    a = s.simulate(s.QuarterCar(), s.ModeFeedback(T.K_4_35), roads.Bump(), 20.0, faults=faults)
    b = s.simulate(s.QuarterCar(), s.ModeFeedback(T.K_4_35), roads.Bump(), 20.0, faults=faults)
    assert np.array_equal(a.effectiveness, b.effectiveness)
    lo = np.array([T.MODES_4_35[m][0] for m in a.mode])
    hi = np.array([T.MODES_4_35[m][1] for m in a.mode])
    assert np.all((lo <= a.effectiveness) & (a.effectiveness <= hi))
    assert len(np.unique(a.effectiveness)) > 5


def test_fixed_partial_fault_of_chapter_5():
    res = s.simulate(
        s.QuarterCar(),
        s.StateFeedback(T.K_4_33),
        roads.Bump(),
        2.0,
        faults=s.MarkovFaults.fixed(0.1, 0.5),
    )
    assert np.all(res.mode == 0) and np.all(res.effectiveness == 0.1)
    np.testing.assert_allclose(res.u_applied, 0.1 * res.u)


# ----------------------------------------------------------------- fuzzy PDC, Chapter 5


def test_memberships_partition_and_reconstruct_one_over_m():
    """Checked through the native law: a PDC law whose rule gains are the vertex values of
    1/m_s reproduces u = (1/m_s(t)) x1 exactly."""
    ranges = T.RANGES_5_5
    vertex = [1 / ranges["m_s"][r[0]] for r in TABLE_5_1]
    gains = [np.array([[v * 1e3, 0, 0, 0]]) for v in vertex]
    car = s.QuarterCar(m_s=s.SinusoidalMass(973, 100), m_u=s.SinusoidalMass.cosine(114, 10))
    res = s.simulate(car, s.FuzzyStateFeedback(gains, ranges), roads.SineSum(), 6.3)
    m_s = 973 + 100 * np.sin(res.t)
    np.testing.assert_allclose(res.u[:, 0], 1e3 * res.x[:, 0] / m_s, rtol=1e-12, atol=1e-18)
    for m in np.linspace(873, 1073, 41):
        h = weights([m, 110.0], [ranges["m_s"], ranges["m_u"]], TABLE_5_1)
        assert np.all((h >= 0) & (h <= 1)) and abs(h.sum() - 1) < 1e-12
        assert abs(sum(hi * vi for hi, vi in zip(h, vertex)) - 1 / m) < 1e-12 / m


def test_fuzzy_feedback_with_delay_and_varying_masses_matches_numpy():
    ranges = T.RANGES_5_5
    car = s.QuarterCar(m_s=s.SinusoidalMass(973, 100), m_u=s.SinusoidalMass.cosine(114, 10))
    gains = [T.K_5_32[0] * 0.2, T.K_5_32[1] * 0.2, T.K_5_32[2] * 0.3, T.K_5_32[3] * 0.2]
    bump = roads.Bump(0.05, 6, 35)
    delay = delays.Sinusoidal(5e-3, 5e-3, 20)
    ctrl = s.FuzzyStateFeedback(gains, ranges)
    res = s.simulate(car, ctrl, bump, 1.5, delay=delay, stroke_limit=0.1)

    def law(t, x, xc, _):
        m = [973 + 100 * math.sin(t), 114 + 10 * math.cos(t)]
        h = weights(m, [ranges["m_s"], ranges["m_u"]], TABLE_5_1)
        return sum(hj * k for hj, k in zip(h, gains)) @ x, np.zeros(0)

    x, _, z1, u = reference(
        car,
        law,
        np.zeros(0),
        1.5,
        1e-3,
        bump=bump,
        delay=lambda t: 5e-3 + 5e-3 * math.sin(20 * t),
        stroke_limit=0.1,
    )
    close(res.x, x)
    close(res.z1, z1)
    close(res.u, u)


def test_premise_outside_its_range():
    car = s.QuarterCar(m_s=s.SinusoidalMass(973, 150))
    ctrl = s.FuzzyStateFeedback(T.K_5_29, T.RANGES_5_5)
    with pytest.raises(s.ControllerError, match="^premise range: .* outside its range"):
        s.simulate(car, ctrl, roads.Bump(), 1.0)
    clamped = s.FuzzyStateFeedback(T.K_5_29, T.RANGES_5_5, clamp=True)
    assert s.simulate(car, clamped, roads.Bump(), 1.0).peak()["force"] > 0
    with pytest.raises(s.ControllerError, match=r"^mass_ranges\['m_s'\]: expected min < max"):
        s.simulate(
            s.QuarterCar(),
            s.FuzzyStateFeedback(T.K_5_29, {"m_s": (1000, 900), "m_u": (104, 124)}),
            roads.Bump(),
            1.0,
        )
    with pytest.raises(s.ControllerError, match=r"^gains: expected one gain per rule \(4 for 2"):
        s.simulate(
            s.QuarterCar(), s.FuzzyStateFeedback(T.K_5_29[:3], T.RANGES_5_5), roads.Bump(), 1.0
        )
    with pytest.raises(s.ControllerError, match=r"^gains\[1\]: expected shape \(1, 4\)"):
        s.simulate(
            s.QuarterCar(),
            s.FuzzyStateFeedback([T.K_5_29[0], np.zeros((2, 4))] * 2, T.RANGES_5_5),
            roads.Bump(),
            1.0,
        )
    with pytest.raises(s.ControllerError, match="^mass_ranges: 'm_x'"):
        s.simulate(
            s.QuarterCar(), s.FuzzyStateFeedback(T.K_5_29[:2], {"m_x": (1, 2)}), roads.Bump(), 1.0
        )


# ------------------------------------------------------------- sliding mode, Chapter 6


def sliding_reference_law(model, gains, ranges, G, lam, eta, phi=None, gamma=None):
    names = list(ranges)
    lo_hi = [ranges[n] for n in names]
    vertex = []
    for rule in TABLE_6_1:
        masses = {n: lo_hi[p][which] for p, (n, which) in enumerate(zip(names, rule))}
        ss = s.HalfCar(**masses).state_space(stroke_limit=0.1)
        vertex.append((ss.A, ss.B))
    m_now = [model.params[n] for n in names]
    h = weights(m_now, lo_hi, TABLE_6_1)
    K = sum(hj * k for hj, k in zip(h, gains))
    # the thesis's double sum sum_i sum_j h_i h_j (A_i + B_i K_j)
    closed = sum(
        h[i] * h[j] * (vertex[i][0] + vertex[i][1] @ gains[j]) for i in range(8) for j in range(8)
    )
    n_u = G.shape[0]

    def law(t, x, xc, _):
        sigma, delta_hat = xc[:n_u], xc[n_u]
        sv = G @ x - sigma
        switch = np.sign(sv) if phi is None else np.clip(sv / phi, -1, 1)
        u = K @ x - (lam + delta_hat * np.linalg.norm(x)) * switch
        if gamma is not None:
            u = u - gamma @ x  # the equivalent control (6.5) subtracts g(x)
        adapt = 0.0 if eta is None else eta * np.linalg.norm(sv) * np.linalg.norm(x)
        dxc = np.concatenate([G @ closed @ x, [adapt]])
        return u, dxc

    return law


@pytest.mark.parametrize("phi, x0, duration", [(0.05, None, 1.0), (None, "offset", 0.03)])
def test_sliding_mode_matches_numpy(phi, x0, duration):
    car = s.HalfCar(m_s=700, m_uf=40.4, m_ur=45)
    bump = roads.Bump(0.1, 2.5, 20)
    if x0 == "offset":
        x0 = np.array([0.01, -0.01, 0.0, 0.0, 0.1, -0.05, 0.0, 0.0])
    ctrl = s.SlidingMode(T.K_6_4, T.RANGES_6_4, T.SURFACE_6_18, 0.5, 0.1, boundary_layer=phi)
    res = s.simulate(
        car, ctrl, bump, duration, x0=x0, stroke_limit=0.1, actuator_nonlinearity=T.NONLINEARITY_6_4
    )
    law = sliding_reference_law(car, T.K_6_4, T.RANGES_6_4, T.SURFACE_6_18, 0.5, 0.1, phi)
    x, xc, z1, u = reference(
        car,
        law,
        np.zeros(3),
        duration,
        1e-3,
        bump=bump,
        x0=x0,
        gamma=T.NONLINEARITY_6_4,
        stroke_limit=0.1,
    )
    close(res.x, x)
    close(res.xc, xc)
    close(res.z1, z1)
    np.testing.assert_allclose(res.s, res.x @ T.SURFACE_6_18.T - res.xc[:, :2])


def test_non_adaptive_law_with_compensation_matches_numpy():
    """(6.16) with a known bound (eta=None, delta_hat = delta0) and the g(x) of (6.5)."""
    car = s.HalfCar(m_s=650, m_uf=40, m_ur=45.2)
    bump = roads.Bump(0.1, 2.5, 20)
    ctrl = s.SlidingMode(
        T.K_6_4,
        T.RANGES_6_4,
        -T.SURFACE_6_18,
        0.5,
        None,
        delta0=0.6,
        boundary_layer=0.01,
        compensation=T.NONLINEARITY_6_4,
    )
    res = s.simulate(
        car, ctrl, bump, 1.0, stroke_limit=0.1, actuator_nonlinearity=T.NONLINEARITY_6_4
    )
    law = sliding_reference_law(
        car, T.K_6_4, T.RANGES_6_4, -T.SURFACE_6_18, 0.5, None, 0.01, gamma=T.NONLINEARITY_6_4
    )
    x, xc, z1, u = reference(
        car,
        law,
        np.array([0.0, 0.0, 0.6]),
        1.0,
        1e-3,
        bump=bump,
        gamma=T.NONLINEARITY_6_4,
        stroke_limit=0.1,
    )
    close(res.x, x)
    close(res.z1, z1)
    assert np.all(res.delta_hat == 0.6)


def test_the_printed_surface_fails_the_reaching_condition():
    """(6.18)'s G makes sum_i h_i G B_i negative definite on the half car, so the proofs'
    V = s^T (G B)^-1 s / 2 is no Lyapunov function and s drifts away from 0; -G satisfies it."""
    car = s.HalfCar(m_s=700, m_uf=40.4, m_ur=45)
    printed = s.SlidingMode(T.K_6_4, T.RANGES_6_4, T.SURFACE_6_18)
    flipped = s.SlidingMode(T.K_6_4, T.RANGES_6_4, -T.SURFACE_6_18)
    assert printed.reaching_margin(car) < 0 < flipped.reaching_margin(car)
    res = s.simulate(
        car,
        printed,
        roads.Bump(0.1, 2.5, 20),
        1.0,
        stroke_limit=0.1,
        actuator_nonlinearity=T.NONLINEARITY_6_4,
    )
    assert np.linalg.norm(res.s[-1]) > 1e-3


def test_sliding_variable_reaches_zero_and_the_estimate_grows():
    """Section 6.4's setting (surface -G of (6.18)) from a perturbed start: s reaches a small
    neighbourhood of 0 in finite time and stays there; delta_hat never decreases."""
    car = s.HalfCar(m_s=700, m_uf=40.4, m_ur=45)
    x0 = np.array([0.0, 0.0, 0.0, 0.0, 1e-3, -5e-4, 0.0, 0.0])
    ctrl = s.SlidingMode(T.K_6_4, T.RANGES_6_4, -T.SURFACE_6_18, 0.5, 0.1)
    res = s.simulate(
        car,
        ctrl,
        roads.Bump(0.1, 2.5, 20),
        3.0,
        x0=x0,
        stroke_limit=0.1,
        actuator_nonlinearity=T.NONLINEARITY_6_4,
    )
    norm_s = np.linalg.norm(res.s, axis=1)
    assert norm_s[0] > 1e-3
    reached = int(np.argmax(norm_s < 5e-5))
    assert 0 < reached and res.t[reached] < 1.0
    assert np.max(norm_s[reached:]) < 1e-4
    assert np.all(np.diff(res.delta_hat) >= 0) and res.delta_hat[-1] > 0
    assert res.constraints_ok()


def test_sliding_mode_bad_input():
    car = s.HalfCar(m_s=700, m_uf=40.4, m_ur=45)
    for kw, name in [
        (dict(lambda_=0.0), "lambda_"),
        (dict(eta=-0.1), "eta"),
        (dict(boundary_layer=0.0), "boundary_layer"),
    ]:
        with pytest.raises(s.ControllerError, match=f"^{name}: expected a positive number"):
            s.SlidingMode(T.K_6_4, T.RANGES_6_4, T.SURFACE_6_18, **kw)
    ctrl = s.SlidingMode(T.K_6_4, T.RANGES_6_4, np.zeros((2, 8)))
    with pytest.raises(s.ControllerError, match="^G: G B_1 is singular"):
        s.simulate(car, ctrl, roads.Bump(), 0.1)
    with pytest.raises(s.ControllerError, match="^actuator_nonlinearity"):
        s.simulate(car, s.Passive(), roads.Bump(), 0.1, actuator_nonlinearity=np.zeros((1, 8)))
