"""Corollary 4.2 (synthesis) and Corollary 4.1 (analysis) of Chapter 4: the thesis values,
the independent verification, the closed loop."""

import dataclasses

import numpy as np
import pytest

import suspension as s
from suspension import roads
from suspension import synthesis as syn
from suspension import thesis as T
from suspension.analysis import state_feedback_hinf_norm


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
