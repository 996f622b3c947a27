"""The native controller laws against independent numpy implementations of the same closed
loops, the Markov fault chain against its generator, and the fuzzy memberships."""

import math

import numpy as np
import pytest
from reference_loop import close, reference
from scipy.signal import place_poles

import suspension as s
from suspension import delays, roads
from suspension import thesis as T
from suspension.controllers import TABLE_5_1, TABLE_6_1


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
    # clamped, the memberships are those of the mass held at its range's end (m_s(t) passes
    # 1073 kg at t = 0.73 s): against the numpy loop, with distinct rule gains
    gains = [T.K_5_32[0] * 0.2, T.K_5_32[1] * 0.2, T.K_5_32[2] * 0.3, T.K_5_32[3] * 0.2]
    clamped = s.FuzzyStateFeedback(gains, T.RANGES_5_5, clamp=True)
    bump = roads.Bump()
    res = s.simulate(car, clamped, bump, 1.0)
    ranges = [T.RANGES_5_5["m_s"], T.RANGES_5_5["m_u"]]

    def law(t, x, xc, _):
        m = [min(max(973 + 150 * math.sin(t), 873.0), 1073.0), 114.0]
        return sum(h * k for h, k in zip(weights(m, ranges, TABLE_5_1), gains)) @ x, np.zeros(0)

    x, _, _, u = reference(car, law, np.zeros(0), 1.0, 1e-3, bump=bump)
    close(res.x, x)
    close(res.u, u)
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
