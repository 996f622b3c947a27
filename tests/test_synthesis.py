"""LMI synthesis and analysis: thesis values, independent verification, closed-loop checks."""

import dataclasses

import numpy as np
import pytest

import suspension as s
from suspension import roads
from suspension import synthesis as syn
from suspension import thesis as T
from suspension.analysis import frequency_response_peak, state_feedback_hinf_norm
from suspension.synthesis import lmi


@pytest.fixture(scope="module")
def corollary_4_2():
    return syn.state_feedback(s.QuarterCar(), u_max=1500, stroke_limit=0.08)


def test_corollary_4_2_reproduces_section_4_4(corollary_4_2):
    d = corollary_4_2
    # thesis 8.1706; its printed gammas are slightly loose bounds, so ours is at or below it
    assert d.gamma == pytest.approx(T.GAMMA_4_33, rel=0.03)
    assert d.gamma <= T.GAMMA_4_33 * 1.01
    assert d.verified and d.status in ("optimal", "optimal_inaccurate")
    ss = s.QuarterCar().state_space(0.08)
    assert np.max(np.linalg.eigvals(ss.A + ss.B @ d.K).real) < 0
    assert d.hinf_norm <= d.gamma
    # the gain is close to the printed K_s (4.33) in its dominant entries
    np.testing.assert_allclose(d.K[0, 1:], T.K_4_33[0, 1:], rtol=0.03)


def test_the_design_meets_its_limits_on_the_section_4_4_bump(corollary_4_2):
    res = s.simulate(s.QuarterCar(), corollary_4_2.controller(), roads.Bump(0.06, 5, 30), 3.0)
    assert res.constraints_ok(u_max=1500)
    passive = s.simulate(s.QuarterCar(), s.Passive(), roads.Bump(0.06, 5, 30), 3.0)
    assert res.peak()["body_acceleration"] < passive.peak()["body_acceleration"]


def test_the_verification_rebuilds_every_inequality(corollary_4_2):
    v = corollary_4_2.verification
    assert set(v.margins) == {
        "Pb > 0",
        "(4.30) performance",
        "(4.31) force",
        "(4.32) constraint 1",
        "(4.32) constraint 2",
    }
    assert all(m < 0 for m in v.margins.values())
    # a perturbed gain with the same certificate fails the rebuilt performance LMI
    P = corollary_4_2.certificate["P"]
    assert np.all(np.linalg.eigvalsh(P) > 0)
    broken = syn.Verification()
    ss = s.QuarterCar().state_space(0.08)
    acl = ss.A + ss.B @ (corollary_4_2.K * 3.0)
    broken.add("Lyapunov", acl.T @ P + P @ acl + 1e3 * np.eye(4))
    assert not broken.ok


def test_corollary_4_1_certifies_the_printed_gain(corollary_4_2):
    a = syn.analyze_state_feedback(s.QuarterCar(), T.K_4_33, u_max=1500, stroke_limit=0.08)
    assert a.verified
    assert a.gamma >= corollary_4_2.gamma * (1 - 1e-4)  # the optimum is a lower bound
    assert a.gamma == pytest.approx(T.GAMMA_4_33, rel=0.01)
    assert a.hinf_norm == pytest.approx(
        state_feedback_hinf_norm(s.QuarterCar().state_space(0.08), T.K_4_33)
    )
    # analysing the synthesised gain returns its own gamma
    again = syn.analyze_state_feedback(
        s.QuarterCar(), corollary_4_2.K, u_max=1500, stroke_limit=0.08
    )
    assert again.gamma == pytest.approx(corollary_4_2.gamma, rel=1e-3)


def test_another_parameter_set():
    car = s.QuarterCar(m_s=320, m_u=40, k_s=18000, k_t=200000, c_s=1000, c_t=10)
    d = syn.state_feedback(car, u_max=1000, stroke_limit=0.1)
    ss = car.state_space(0.1)
    assert d.verified and d.hinf_norm <= d.gamma
    assert np.max(np.linalg.eigvals(ss.A + ss.B @ d.K).real) < 0
    tighter = syn.state_feedback(car, u_max=200, stroke_limit=0.1)
    assert tighter.verified and tighter.gamma > d.gamma  # less force costs performance


def test_an_infeasible_request_raises_synthesis_error():
    ss = s.QuarterCar().state_space(0.08)
    unstable = dataclasses.replace(ss, A=ss.A + 5.0 * np.eye(4), B=np.zeros((4, 1)))
    with pytest.raises(s.synthesis.SynthesisError) as info:
        syn.state_feedback(unstable, u_max=1500)
    assert info.value.status in ("infeasible", "infeasible_inaccurate", "solver_error")
    with pytest.raises(s.synthesis.SynthesisError):
        syn.analyze_state_feedback(ss, np.array([[0.0, 0.0, 5e4, 0.0]]), u_max=1500)


def test_bad_input():
    with pytest.raises(s.SettingsError, match="^u_max"):
        syn.state_feedback(s.QuarterCar(), u_max=-1)
    with pytest.raises(s.SettingsError, match="^rho"):
        syn.state_feedback(s.QuarterCar(), u_max=1500, rho=0)
    with pytest.raises(s.SettingsError, match=r"^K: expected shape \(1, 4\)"):
        syn.analyze_state_feedback(s.QuarterCar(), np.zeros((2, 4)))
    with pytest.raises(s.SettingsError, match="^K: expected finite"):
        syn.analyze_state_feedback(s.QuarterCar(), [[np.nan, 0, 0, 0]])
    with pytest.raises(s.SettingsError, match="^plant"):
        syn.state_feedback("quarter", u_max=1500)


# ------------------------------------------------------------ Theorem 4.2 / 4.1, Chapter 4

FT = dict(u_max=1500, stroke_limit=0.08)


@pytest.mark.parametrize(
    "modes, thesis_gamma",
    [(T.MODES_4_35, T.GAMMA_4_35), (T.MODES_4_38, T.GAMMA_4_38)],
    ids=["faulty modes I-III", "normal, partial, outage"],
)
def test_theorem_4_2_reproduces_section_4_4(modes, thesis_gamma):
    d = syn.fault_tolerant_state_feedback(
        s.QuarterCar(), generator=T.GENERATOR_4_4, modes=modes, **FT
    )
    assert d.verified
    assert d.gamma == pytest.approx(thesis_gamma, rel=0.03)
    assert d.gamma <= thesis_gamma * 1.01
    ss = s.QuarterCar().state_space(0.08)
    for (lo, hi), K, norm in zip(modes, d.K, d.hinf_norm):
        for m_a in (lo, hi):  # every effectiveness of the mode's interval ends is stable
            assert np.max(np.linalg.eigvals(ss.A + m_a * ss.B @ K).real) < 0
        # a mode frozen forever is not the jump system gamma bounds (the outage mode is the
        # passive car), so its norm is reported, finite, not bounded by gamma
        assert np.isfinite(norm)
    if modes == T.MODES_4_38:
        assert not np.any(d.K[2])  # the outage gain never enters the loop


def test_theorem_4_1_certifies_the_printed_gains():
    a = syn.analyze_fault_tolerant_state_feedback(
        s.QuarterCar(), T.K_4_35, generator=T.GENERATOR_4_4, modes=T.MODES_4_35, **FT
    )
    assert a.verified
    assert a.gamma == pytest.approx(T.GAMMA_4_35, rel=0.01)


@pytest.mark.parametrize("k", sorted(T.TABLE_4_1))
def test_table_4_1_scaled_generator(k):
    d = syn.fault_tolerant_state_feedback(
        s.QuarterCar(), generator=k * T.GENERATOR_4_4, modes=T.MODES_4_38, **FT
    )
    assert d.verified and d.gamma == pytest.approx(T.TABLE_4_1[k], rel=0.03)


@pytest.mark.parametrize("lo", sorted(T.TABLE_4_2))
def test_table_4_2_mode_bounds(lo):
    d = syn.fault_tolerant_state_feedback(
        s.QuarterCar(), generator=T.GENERATOR_4_4, modes=((1, 1), (lo, 1), (0, 0)), **FT
    )
    assert d.verified and d.gamma == pytest.approx(T.TABLE_4_2[lo], rel=0.03)


def test_a_fault_tolerant_design_simulates_under_markov_faults():
    d = syn.fault_tolerant_state_feedback(
        s.QuarterCar(), generator=T.GENERATOR_4_4, modes=T.MODES_4_35, **FT
    )
    faults = s.MarkovFaults(T.GENERATOR_4_4, T.MODES_4_35, seed=1, effectiveness="uniform")
    res = s.simulate(s.QuarterCar(), d.controller(), roads.Bump(0.06, 5, 30), 3.0, faults=faults)
    assert res.constraints_ok()  # |z2| <= 1
    assert res.peak("u_applied")["applied_force"] <= 1500  # the bound is on |m_a u|


def test_fault_tolerant_bad_input():
    with pytest.raises(s.SettingsError, match="^generator: off-diagonal"):
        syn.fault_tolerant_state_feedback(
            s.QuarterCar(), generator=[[-1, -1], [1, -1]], modes=[(0, 1)] * 2, **FT
        )
    with pytest.raises(s.SettingsError, match="^generator: each row"):
        syn.fault_tolerant_state_feedback(
            s.QuarterCar(), generator=[[-1, 2], [1, -1]], modes=[(0, 1)] * 2, **FT
        )
    with pytest.raises(s.SettingsError, match="^modes: mode 1"):
        syn.fault_tolerant_state_feedback(
            s.QuarterCar(), generator=T.GENERATOR_4_4, modes=[(0, 1), (0.8, 0.2), (0, 0)], **FT
        )
    with pytest.raises(s.SettingsError, match="^modes: expected 3"):
        syn.fault_tolerant_state_feedback(
            s.QuarterCar(), generator=T.GENERATOR_4_4, modes=[(0, 1)], **FT
        )
    with pytest.raises(s.SettingsError, match=r"^gains\[0\]"):
        syn.analyze_fault_tolerant_state_feedback(
            s.QuarterCar(), [np.zeros((2, 4))] * 3, generator=T.GENERATOR_4_4, modes=T.MODES_4_35
        )


# ---------------------------------------------------------------- Theorem 6.1, Chapter 6


@pytest.fixture(scope="module")
def theorem_6_1():
    return syn.sliding_mode_design(s.HalfCar(), T.RANGES_6_4, stroke_limit=0.1, tyre_rows="printed")


def test_theorem_6_1_reproduces_section_6_4(theorem_6_1):
    """With the printed tyre rows of (2.17), as the thesis computed it (thesis 5.8483)."""
    d = theorem_6_1
    assert d.verified and len(d.K) == 8
    assert d.gamma == pytest.approx(T.GAMMA_6_4, rel=0.03)
    assert d.gamma <= T.GAMMA_6_4 * 1.01
    for ss, K, norm in zip(syn_vertices(), d.K, d.hinf_norm):
        assert np.max(np.linalg.eigvals(ss.A + ss.B @ K).real) < 0
        assert norm <= d.gamma


def test_theorem_6_1_design_hands_the_sliding_law_to_the_simulator(theorem_6_1):
    ctrl = theorem_6_1.controller(lambda_=0.5, eta=0.1)
    assert isinstance(ctrl, s.SlidingMode) and len(ctrl.gains) == 8
    np.testing.assert_array_equal(ctrl.G, -T.SURFACE_6_18)  # the sign that reaches s = 0


def syn_vertices():
    from suspension.uncertainty import fuzzy_model

    return fuzzy_model(s.HalfCar(), T.RANGES_6_4, stroke_limit=0.1, tyre_rows="printed")


def test_surface_checks():
    plants = syn_vertices()
    syn.check_surface(T.SURFACE_6_18, plants)
    with pytest.raises(s.SettingsError, match="^G: G B1_1"):
        syn.check_surface(np.eye(2, 8, k=2), plants)
    with pytest.raises(s.SettingsError, match="^G: G B_1 is singular"):
        syn.check_surface(np.zeros((2, 8)), plants)


def test_uncertainty_vertices():
    from suspension.uncertainty import fuzzy_vertices, polytope_vertices

    corners = polytope_vertices(s.HalfCar(), {"m_uf": (36, 44), "m_ur": (40.5, 49.5)})
    assert [(v.params["m_uf"], v.params["m_ur"]) for v in corners] == [
        (36, 40.5),
        (36, 49.5),
        (44, 40.5),
        (44, 49.5),
    ]
    rules = fuzzy_vertices(s.QuarterCar(), T.RANGES_5_5)
    assert [(v.params["m_s"], v.params["m_u"]) for v in rules] == [
        (873, 104),
        (873, 124),
        (1073, 104),
        (1073, 124),
    ]  # Table 5.1
    with pytest.raises(s.ModelError, match="^mass_ranges"):
        polytope_vertices(s.HalfCar(), {"m_x": (1, 2)})


# ------------------------------------------------------------- Corollary 5.2, Chapter 5


def test_corollary_5_2_reproduces_section_5_5():
    d = syn.fuzzy_state_feedback(
        s.QuarterCar(), T.RANGES_5_5, delay_max=0.01, mu=0.1, stroke_limit=0.1
    )
    assert d.verified
    assert d.gamma == pytest.approx(T.GAMMA_5_29, rel=0.03)
    assert d.gamma <= T.GAMMA_5_29 * 1.01
    # j enters only through Y_j, so the four rule gains coincide, as (5.29) prints them
    for k in d.K[1:]:
        np.testing.assert_allclose(k, d.K[0], rtol=1e-3)
    np.testing.assert_allclose(d.K[0], T.K_5_29[0], rtol=0.1)
    from suspension.uncertainty import fuzzy_model

    for ss, k, norm in zip(
        fuzzy_model(s.QuarterCar(), T.RANGES_5_5, stroke_limit=0.1), d.K, d.hinf_norm
    ):
        assert np.max(np.linalg.eigvals(ss.A + ss.B @ k).real) < 0
        assert norm <= d.gamma  # the delay-free loop at each vertex
    assert max(d.delayed_hinf_norm[0.01]) <= d.gamma  # and with the constant 10 ms delay
    # the design runs in the native loop with the thesis's delay and varying masses
    car = s.QuarterCar(m_s=s.SinusoidalMass(973, 100), m_u=s.SinusoidalMass.cosine(114, 10))
    ctrl = s.FuzzyStateFeedback(d.K, T.RANGES_5_5)
    res = s.simulate(
        car,
        ctrl,
        roads.Bump(0.05, 6, 35),
        3.0,
        stroke_limit=0.1,
        delay=s.delays.Sinusoidal(5e-3, 5e-3, 20),
    )
    assert res.constraints_ok()


def test_fuzzy_bad_input():
    with pytest.raises(s.SettingsError, match="^delay_max"):
        syn.fuzzy_state_feedback(s.QuarterCar(), T.RANGES_5_5, delay_max=0, mu=0.1)
    with pytest.raises(s.SettingsError, match="^mu"):
        syn.fuzzy_state_feedback(s.QuarterCar(), T.RANGES_5_5, delay_max=0.01, mu=1.5)


def test_theorem_5_2_printed_gamma_is_the_value_at_j_a_0_8():
    d = syn.fuzzy_state_feedback(
        s.QuarterCar(),
        T.RANGES_5_5,
        delay_max=0.01,
        mu=0.1,
        stroke_limit=0.1,
        fault=(0.1, 0.5),
        fault_ratio=0.8,
        margin=1e-5,
    )
    assert d.verified
    assert d.gamma == pytest.approx(T.GAMMA_5_32, rel=0.03)


@pytest.mark.parametrize(
    "ratio, expected",
    [(None, 16.13), (0.2, 5.79)],
    ids=["J_a by its definition (0.667)", "J_a as printed (0.2)"],
)
def test_theorem_5_2_at_the_stated_fault_interval(ratio, expected):
    """Section 5.5's fault m_a in [0.1, 0.5]. The thesis's printed 28.6991 belongs to
    J_a = 0.8, not to its stated interval (docs/reproduction.md); these are the values at
    the definition J_a = (hi - lo)/(hi + lo) = 0.667 and at the printed J_a = 0.2, against
    the values re-derived with Clarabel in ../shared/thesis-notes.md."""
    d = syn.fuzzy_state_feedback(
        s.QuarterCar(),
        T.RANGES_5_5,
        delay_max=0.01,
        mu=0.1,
        stroke_limit=0.1,
        fault=(0.1, 0.5),
        fault_ratio=ratio,
    )
    assert d.verified and d.theorem == "Theorem 5.2"
    assert d.gamma == pytest.approx(expected, rel=0.01)
    from suspension.uncertainty import fuzzy_model

    for ss, k in zip(fuzzy_model(s.QuarterCar(), T.RANGES_5_5, stroke_limit=0.1), d.K):
        for m_a in (0.1, 0.5):
            assert np.max(np.linalg.eigvals(ss.A + m_a * ss.B @ k).real) < 0


# ------------------------------------------------------- delayed frequency responses


def test_frequency_response_without_delay_matches_python_control():
    from suspension.analysis import frequency_response, frequency_response_peak

    ss = s.QuarterCar().state_space(0.08)
    ctrl = s.StateFeedback(T.K_4_33)
    omega = np.logspace(0, 2, 7)
    import control

    a, b, c, d = (ss.A + ss.B @ T.K_4_33, ss.B1, ss.C1 + ss.D1 @ T.K_4_33, np.zeros((1, 1)))
    ref = control.ss(a, b, c, d)(1j * omega)
    np.testing.assert_allclose(
        frequency_response(ss, ctrl, omega)[:, 0, 0], ref.ravel(), rtol=1e-10
    )
    peak, _ = frequency_response_peak(ss, ctrl)
    assert peak == pytest.approx(state_feedback_hinf_norm(ss, T.K_4_33), rel=1e-6)


def test_delayed_frequency_response_matches_the_native_delay_line():
    """Steady-state sine response of the native loop with a 20 ms delay: the amplitude of the
    body acceleration over the ground-velocity amplitude is |T(jw)| with e^{-jwd}."""
    from suspension.analysis import frequency_response

    car = s.QuarterCar()
    ss = car.state_space(0.08)
    ctrl = s.StateFeedback(T.K_4_33)
    omega, amp = 2 * np.pi * 1.5, 0.01  # road z_r = amp sin(w t): velocity amplitude amp w
    res = s.simulate(
        car, ctrl, roads.SineSum(((amp, omega),)), 20.0, dt=1e-4, delay=s.delays.Constant(0.02)
    )
    tail = res.t > 14.0
    measured = np.max(np.abs(res.z1[tail, 0])) / (amp * omega)
    expected = abs(frequency_response(ss, ctrl, [omega], delay=0.02)[0, 0, 0])
    assert measured == pytest.approx(expected, rel=2e-3)
    undelayed = abs(frequency_response(ss, ctrl, [omega])[0, 0, 0])
    assert abs(expected / undelayed - 1) > 0.01  # the delay matters at this frequency


def test_corollary_5_1_certifies_the_printed_gains():
    """The printed (5.29) gains, re-analysed with the exact P-form of Corollary 5.1, certify a
    bound below the synthesis optimum (the synthesis uses -P R^-1 P <= R - 2P); the bound
    exceeds every vertex's constant-delay peak gain for delays up to d_bar."""
    from suspension.analysis import frequency_response_peak
    from suspension.uncertainty import fuzzy_model

    a = syn.analyze_fuzzy_state_feedback(
        s.QuarterCar(), T.K_5_29, T.RANGES_5_5, delay_max=0.01, mu=0.1, stroke_limit=0.1
    )
    assert a.verified and a.theorem == "Corollary 5.1"
    assert a.gamma < T.GAMMA_5_29
    for ss in fuzzy_model(s.QuarterCar(), T.RANGES_5_5, stroke_limit=0.1):
        for d in (0.0, 0.005, 0.01):
            peak, _ = frequency_response_peak(ss, s.StateFeedback(T.K_5_29[0]), delay=d)
            assert peak < a.gamma
    with pytest.raises(s.SettingsError, match="^gains: expected 4"):
        syn.analyze_fuzzy_state_feedback(
            s.QuarterCar(), T.K_5_29[:2], T.RANGES_5_5, delay_max=0.01, mu=0.1, stroke_limit=0.1
        )


# ------------------------------------------------------ Theorem 3.2 / 3.1, Chapter 3.2

DP = dict(delay_min=1e-3, delay_max=5e-3, tyre_rows="printed")


@pytest.fixture(scope="module")
def theorem_3_2():
    return syn.delay_partitioned_state_feedback(s.HalfCar(), partitions=1, **DP)


def test_theorem_3_2_reproduces_section_3_2(theorem_3_2):
    d = theorem_3_2
    # thesis 7.1277 with m = 1, computed with the printed k_s tyre rows (docs/reproduction.md)
    assert d.gamma == pytest.approx(T.GAMMA_3_2["m1"], rel=0.03)
    assert d.gamma <= T.GAMMA_3_2["m1"] * 1.01
    assert d.verified and d.K.shape == (2, 8)
    ss = s.HalfCar().state_space(0.08, tyre_rows="printed")
    assert np.max(np.linalg.eigvals(ss.A + ss.B @ d.K).real) < 0
    assert max(d.hinf_norm) <= d.gamma
    # the exact delayed response at the delay range's ends stays below the bound
    assert set(d.delayed_hinf_norm) == {1e-3, 5e-3}
    assert max(max(v) for v in d.delayed_hinf_norm.values()) <= d.gamma
    # the rebuilt inequalities are the thesis's (3.29)-(3.31), X_j column included
    assert {"(3.29) i=1", "(3.30) i=1", "(3.31) vertex 1 constraint 4"} <= set(
        d.verification.margins
    )
    assert d.certificate["X"][0].shape == (4 * 8 + 2, 8)


def test_theorem_3_2_design_holds_its_limits_under_the_section_3_2_delay(theorem_3_2):
    """d(t) = 1 + 4 |sin t| ms on the bump (3.41): stable, strokes and tyre loads within 1."""
    t = np.linspace(0, 3, 3001)
    delay = s.delays.Sampled(t, 1e-3 + 4e-3 * np.abs(np.sin(t)))
    bump = roads.Bump(height=0.1, length=2.0, speed_kmh=10.0)
    res = s.simulate(
        s.HalfCar(), theorem_3_2.controller(), bump, 3.0, dt=1e-4, delay=delay, tyre_rows="printed"
    )
    passive = s.simulate(s.HalfCar(), s.Passive(), bump, 3.0, dt=1e-4, tyre_rows="printed")
    assert res.constraints_ok()
    assert res.peak()["heave_acceleration"] < passive.peak()["heave_acceleration"]


def test_theorem_3_1_certifies_the_design_and_a_quarter_car(theorem_3_2):
    a = syn.analyze_delay_partitioned_state_feedback(s.HalfCar(), theorem_3_2.K, **DP)
    assert a.verified
    assert a.gamma <= theorem_3_2.gamma * (1 + 1e-3)  # analysis needs no S - 2P bound
    # another parameter set: the quarter car with m = 2 and a 2-6 ms delay range
    d = syn.delay_partitioned_state_feedback(
        s.QuarterCar(), delay_min=2e-3, delay_max=6e-3, partitions=2, stroke_limit=0.08
    )
    assert d.verified and d.hinf_norm[0] <= d.gamma
    longer = syn.delay_partitioned_state_feedback(
        s.QuarterCar(), delay_min=2e-3, delay_max=15e-3, partitions=2, stroke_limit=0.08
    )
    assert longer.gamma > d.gamma  # a longer delay costs performance


def test_theorem_3_2_infeasible_request_raises():
    ss = s.QuarterCar().state_space(0.08)
    unstable = dataclasses.replace(ss, A=ss.A + 5.0 * np.eye(4), B=np.zeros((4, 1)))
    with pytest.raises(s.synthesis.SynthesisError):
        syn.delay_partitioned_state_feedback(unstable, delay_min=1e-3, delay_max=5e-3)


@pytest.mark.skipif(not lmi.sdpa_installed(), reason="the sdpa extra is not installed")
def test_theorem_3_2_sdpa_and_clarabel_agree():
    """The two solvers of the delay designs reach the same gamma, each point verified."""
    args = dict(delay_min=2e-3, delay_max=6e-3, partitions=2, stroke_limit=0.08)
    by = {
        name: syn.delay_partitioned_state_feedback(s.QuarterCar(), solver=name, **args)
        for name in ("sdpa", "clarabel")
    }
    assert all(d.verified and d.settings["solver"] == n for n, d in by.items())
    assert by["sdpa"].gamma == pytest.approx(by["clarabel"].gamma, rel=1e-3)
    # SDPA calls this analysis infeasible (docs/performance.md): 'auto' falls back to Clarabel
    a = syn.analyze_delay_partitioned_state_feedback(
        s.QuarterCar(), by["clarabel"].K, solver="auto", **args
    )
    assert a.verified and a.gamma <= by["clarabel"].gamma * (1 + 1e-3)


def test_solver_auto_falls_back_to_clarabel(monkeypatch):
    monkeypatch.setattr(lmi, "sdpa_installed", lambda: True)
    tried = []

    def design(name):
        tried.append(name)
        if name == "sdpa":
            raise s.synthesis.SynthesisError("numerical trouble", status="solver_error")
        return name

    assert lmi.with_solver_fallback(design, "auto") == "clarabel" and tried == ["sdpa", "clarabel"]
    with pytest.raises(s.synthesis.SynthesisError):  # a named solver is not replaced
        lmi.with_solver_fallback(design, "sdpa")
    monkeypatch.setattr(lmi, "sdpa_installed", lambda: False)
    assert lmi.solver_choice("auto") == "clarabel"
    with pytest.raises(s.SettingsError, match="^solver: 'sdpa' needs the sdpa-python"):
        lmi.solver_choice("sdpa")
    with pytest.raises(s.SettingsError, match="^solver: expected one of"):
        syn.delay_partitioned_state_feedback(
            s.QuarterCar(), delay_min=1e-3, delay_max=5e-3, solver="mosek"
        )


def test_delay_partitioned_bad_input():
    with pytest.raises(s.SettingsError, match="^delay_min, delay_max"):
        syn.delay_partitioned_state_feedback(s.QuarterCar(), delay_min=5e-3, delay_max=1e-3)
    with pytest.raises(s.SettingsError, match="^plant: expected at least one vertex"):
        syn.delay_partitioned_state_feedback([], delay_min=1e-3, delay_max=5e-3)
    with pytest.raises(s.SettingsError, match="^partitions"):
        syn.delay_partitioned_state_feedback(
            s.QuarterCar(), delay_min=1e-3, delay_max=5e-3, partitions=0
        )
    with pytest.raises(s.SettingsError, match="^delay_min"):
        syn.delay_partitioned_state_feedback(s.QuarterCar(), delay_min=np.nan, delay_max=5e-3)
    with pytest.raises(s.SettingsError, match=r"^K: expected shape \(2, 8\)"):
        syn.analyze_delay_partitioned_state_feedback(
            s.HalfCar(), np.zeros((1, 4)), delay_min=1e-3, delay_max=5e-3
        )


# ----------------------------------------------------- Corollary 3.2 / 3.1, Chapter 3.3

OF = dict(u_max=2000, stroke_limit=0.035)


@pytest.fixture(scope="module")
def corollary_3_2():
    return syn.output_feedback(s.QuarterCar(), **OF)


def test_corollary_3_2_reproduces_section_3_3(corollary_3_2):
    d = corollary_3_2
    assert d.gamma == pytest.approx(T.GAMMA_3_77, rel=0.03)
    assert d.verified
    assert isinstance(d.K, s.OutputFeedback)
    assert d.hinf_norm <= d.gamma
    # the infimum is not attained: a tighter bound on S costs gamma
    loose = syn.output_feedback(s.QuarterCar(), s_bound=1e2, **OF)
    assert loose.verified and loose.gamma > d.gamma


def test_corollary_3_2_controller_meets_its_limits_on_the_bump(corollary_3_2):
    bump = roads.Bump(0.06, 5, 25)  # Section 3.3.3
    # the design has a pole near -5e4 rad/s: RK4 needs dt well below 1/5e4 s
    run = dict(dt=5e-6, record_every=20, stroke_limit=0.035)
    res = s.simulate(s.QuarterCar(), corollary_3_2.controller(), bump, 1.5, **run)
    passive = s.simulate(s.QuarterCar(), s.Passive(), bump, 1.5, **run)
    assert res.constraints_ok(u_max=2000)
    assert res.peak()["body_acceleration"] < passive.peak()["body_acceleration"]


def test_corollary_3_1_certifies_a_design_and_rejects_the_printed_controller():
    d = syn.output_feedback(s.QuarterCar(), s_bound=1e2, **OF)
    a = syn.analyze_output_feedback(s.QuarterCar(), d.K, **OF)
    assert a.verified and a.gamma <= d.gamma * (1 + 1e-3)
    # the printed (3.77), rounded to 4 digits, closes an unstable loop
    printed = s.OutputFeedback(Acd=None, **T.CONTROLLER_3_77)
    with pytest.raises(s.synthesis.SynthesisError, match="unstable"):
        syn.analyze_output_feedback(s.QuarterCar(), printed, **OF)


def test_output_feedback_other_car_infeasible_and_bad_input():
    car = s.QuarterCar(m_s=320, m_u=40, k_s=18000, k_t=200000, c_s=1000, c_t=10)
    d = syn.output_feedback(car, u_max=1000, stroke_limit=0.1)
    assert d.verified and d.hinf_norm <= d.gamma
    ss = s.QuarterCar().state_space(0.035)
    unstable = dataclasses.replace(ss, A=ss.A + 5.0 * np.eye(4), B=np.zeros((4, 1)))
    with pytest.raises(s.synthesis.SynthesisError):
        syn.output_feedback(unstable, u_max=2000)
    with pytest.raises(s.SettingsError, match="^C: expected 4 columns"):
        syn.output_feedback(s.QuarterCar(), u_max=2000, C=[[1, 1, 1]])
    with pytest.raises(s.SettingsError, match="^s_bound"):
        syn.output_feedback(s.QuarterCar(), u_max=2000, s_bound=-1)
    with pytest.raises(s.SettingsError, match="^controller"):
        syn.analyze_output_feedback(s.QuarterCar(), np.zeros((1, 4)))


# ----------------------------------------------------- Theorem 3.4 / 3.3, Chapter 3.3


@pytest.fixture(scope="module")
def theorem_3_4():
    return syn.output_feedback(s.QuarterCar(), delay_max=5e-3, **OF)


def test_theorem_3_4_reproduces_table_3_1_at_5_ms(theorem_3_4):
    d = theorem_3_4
    assert d.theorem == "Theorem 3.4"
    assert d.gamma == pytest.approx(T.TABLE_3_1[0.005], rel=0.03)
    assert d.verified and d.hinf_norm <= d.gamma
    assert np.any(d.K.Acd != 0)  # the delayed controller-state term of (3.46)
    # the bound covers every constant delay up to d_bar: the exact delayed response peak
    assert d.delayed_hinf_norm[5e-3][0] <= d.gamma
    ss = s.QuarterCar().state_space(0.035)
    for delay in (1e-3, 5e-3):
        peak, _ = frequency_response_peak(ss, d.K, delay=delay)
        assert peak <= d.gamma


def test_theorem_3_3_certifies_the_delayed_design(theorem_3_4):
    a = syn.analyze_output_feedback(s.QuarterCar(), theorem_3_4.K, delay_max=5e-3, **OF)
    assert a.theorem == "Theorem 3.3" and a.verified
    # Theorem 3.4's certificate maps onto one of Theorem 3.3 at its gamma; the analysis
    # solve is less accurate on this stiff loop (poles to -1e4 rad/s), see docs
    assert a.gamma == pytest.approx(theorem_3_4.gamma, rel=0.15)


def test_a_longer_delay_bound_costs_performance(theorem_3_4):
    longer = syn.output_feedback(s.QuarterCar(), delay_max=10e-3, **OF)
    assert longer.verified and longer.gamma > theorem_3_4.gamma
    assert longer.gamma == pytest.approx(T.TABLE_3_1[0.010], rel=0.03)


def test_theorem_3_4_on_another_car():
    car = s.QuarterCar(m_s=320, m_u=40, k_s=18000, k_t=200000, c_s=1000, c_t=10)
    d = syn.output_feedback(car, u_max=1000, stroke_limit=0.1, delay_max=10e-3)
    assert d.verified and d.hinf_norm <= d.gamma
    assert d.delayed_hinf_norm[10e-3][0] <= d.gamma


def test_delayed_output_feedback_bad_input():
    with pytest.raises(s.SettingsError, match="^mu"):
        syn.output_feedback(s.QuarterCar(), u_max=2000, delay_max=5e-3, mu=1.5)
    with pytest.raises(s.SettingsError, match="^theta_r"):
        syn.output_feedback(s.QuarterCar(), u_max=2000, delay_max=5e-3, theta_r=0)
    with pytest.raises(s.SettingsError, match="^delay_max"):
        syn.output_feedback(s.QuarterCar(), u_max=2000, delay_max=-5e-3)


def test_theorem_5_1_analyses_the_printed_reliable_gains():
    """The printed (5.32) under m_a in [0.1, 0.5] at the printed J_a = 0.8 reading: verified,
    and above the printed gamma 28.6991, which these gains therefore do not certify."""
    a = syn.analyze_fuzzy_state_feedback(
        s.QuarterCar(),
        T.K_5_32,
        T.RANGES_5_5,
        delay_max=0.01,
        mu=0.1,
        stroke_limit=0.1,
        fault=(0.1, 0.5),
        fault_ratio=0.8,
    )
    assert a.theorem == "Theorem 5.1" and a.verified
    assert a.gamma > T.GAMMA_5_32
    assert set(k.split()[0] for k in a.verification.margins) >= {"(5.8)", "(5.9)", "(5.10)"}


def test_theorem_6_1_analysis_certifies_the_printed_gains(theorem_6_1):
    a = syn.analyze_sliding_mode_design(
        s.HalfCar(), T.K_6_4, T.RANGES_6_4, stroke_limit=0.1, tyre_rows="printed"
    )
    assert a.verified
    assert a.gamma >= theorem_6_1.gamma * (1 - 1e-4)  # the synthesis optimum is a lower bound
    assert a.gamma == pytest.approx(T.GAMMA_6_4, rel=0.03)
    # (our own design's gains, of order 1e9 at the unattained infimum, are beyond the solver)
