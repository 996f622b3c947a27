"""Corollaries 5.1-5.2 and Theorems 5.1-5.2: the fuzzy and reliable fuzzy designs of Section
5.5 and the analyses of the printed gains."""

import numpy as np
import pytest

import suspension as s
from suspension import roads
from suspension import synthesis as syn
from suspension import thesis as T
from suspension.analysis import frequency_response_peak
from suspension.synthesis import lmi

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


@pytest.mark.skipif(not lmi.sdpa_installed(), reason="the sdpa extra is not installed")
def test_fuzzy_design_and_analysis_agree_with_either_solver():
    """SDPA (what 'auto' takes when installed) and Clarabel reach the same gamma, each point
    verified and its solver recorded; a named solver is kept. Both end 'optimal_inaccurate'
    (the optimum lies on the boundary) and each analyses its own solver's gain, so the
    analyses agree to the designs' accuracy, not the solvers' tolerance: 6e-5 apart for the
    designs and 1.2e-4 for the analyses on an AVX-512 Xeon, within 1e-4 on another machine."""
    args = dict(delay_max=0.01, mu=0.1, stroke_limit=0.1)
    masses = {"m_s": (873.0, 1073.0)}
    by = {}
    for name in ("sdpa", "clarabel"):
        d = syn.fuzzy_state_feedback(s.QuarterCar(), masses, solver=name, **args)
        a = syn.analyze_fuzzy_state_feedback(s.QuarterCar(), d.K, masses, solver=name, **args)
        assert d.verified and a.verified
        assert d.settings["solver"] == a.settings["solver"] == name
        by[name] = (d.gamma, a.gamma)
    assert by["sdpa"][0] == pytest.approx(by["clarabel"][0], rel=1e-4)
    assert by["sdpa"][1] == pytest.approx(by["clarabel"][1], rel=3e-4)
    with pytest.raises(s.SettingsError, match="^solver"):
        syn.fuzzy_state_feedback(s.QuarterCar(), masses, solver="mosek", **args)


def test_theorem_5_2_printed_gamma_is_the_value_at_j_a_0_8():
    d = syn.fuzzy_state_feedback(
        s.QuarterCar(),
        T.RANGES_5_5,
        delay_max=0.01,
        mu=0.1,
        stroke_limit=0.1,
        fault=(0.1, 0.5),
        fault_ratio=0.8,
    )
    assert d.verified
    assert d.gamma == pytest.approx(T.GAMMA_5_32, rel=0.03)


@pytest.mark.parametrize(
    "fault, expected",
    [((0.1, 0.5), 16.13), ((0.24, 0.36), 5.79)],
    ids=["J_a by its definition (0.667)", "J_a as printed (0.2): m_a in [0.24, 0.36]"],
)
def test_theorem_5_2_at_the_stated_fault_interval(fault, expected):
    """Section 5.5's fault m_a in [0.1, 0.5]. The thesis's printed 28.6991 belongs to
    J_a = 0.8, not to its stated interval (docs/reproduction.md); these are the values at
    the definition J_a = (hi - lo)/(hi + lo) = 0.667 and at the printed J_a = 0.2, which with
    M_a0 = 0.3 certifies m_a in [0.24, 0.36] only, against the values re-derived with Clarabel
    in the thesis notes. The printed J_a for the stated interval is refused: it would claim
    effectivenesses it does not certify."""
    d = syn.fuzzy_state_feedback(
        s.QuarterCar(), T.RANGES_5_5, delay_max=0.01, mu=0.1, stroke_limit=0.1, fault=fault
    )
    assert d.verified and d.theorem == "Theorem 5.2"
    assert d.gamma == pytest.approx(expected, rel=0.01)
    from suspension.uncertainty import fuzzy_model

    for ss, k in zip(fuzzy_model(s.QuarterCar(), T.RANGES_5_5, stroke_limit=0.1), d.K):
        for m_a in fault:
            assert np.max(np.linalg.eigvals(ss.A + m_a * ss.B @ k).real) < 0
    with pytest.raises(s.SettingsError, match="fault_ratio"):
        syn.fuzzy_state_feedback(
            s.QuarterCar(), T.RANGES_5_5, delay_max=0.01, mu=0.1, fault=(0.1, 0.5), fault_ratio=0.2
        )


def test_corollary_5_1_certifies_the_printed_gains():
    """The printed (5.29) gains, re-analysed with the exact P-form of Corollary 5.1, certify a
    bound below the synthesis optimum (the synthesis uses -P R^-1 P <= R - 2P); the bound
    exceeds every vertex's constant-delay peak gain for delays up to d_bar."""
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
