"""Corollaries 3.1-3.2 and Theorems 3.3-3.4: the dynamic output feedback of Section 3.3,
without and with an actuator delay (Table 3.1)."""

import dataclasses

import numpy as np
import pytest

import suspension as s
from suspension import roads
from suspension import synthesis as syn
from suspension import thesis as T
from suspension.analysis import frequency_response_peak

# ----------------------------------------------------- Corollary 3.2 / 3.1, Chapter 3.3

LIMITS = dict(u_max=2000, stroke_limit=0.035)
OF = dict(C=T.MEASUREMENT_3_77, **LIMITS)
STROKE_AND_BODY_VELOCITY = [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]]
"""A user's sensors: a stroke sensor and the body's velocity (an integrated accelerometer)."""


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
    a = syn.analyze_output_feedback(s.QuarterCar(), d.K, **LIMITS)
    assert a.verified and a.gamma <= d.gamma * (1 + 1e-3)
    # the printed (3.77), rounded to 4 digits, closes an unstable loop
    printed = s.OutputFeedback(Acd=None, C=T.MEASUREMENT_3_77, **T.CONTROLLER_3_77)
    with pytest.raises(s.synthesis.SynthesisError, match="unstable"):
        syn.analyze_output_feedback(s.QuarterCar(), printed, **LIMITS)


def test_output_feedback_other_car_infeasible_and_bad_input():
    car = s.QuarterCar(m_s=320, m_u=40, k_s=18000, k_t=200000, c_s=1000, c_t=10)
    d = syn.output_feedback(car, C=STROKE_AND_BODY_VELOCITY, u_max=1000, stroke_limit=0.1)
    assert d.verified and d.hinf_norm <= d.gamma
    ss = s.QuarterCar().state_space(0.035)
    unstable = dataclasses.replace(ss, A=ss.A + 5.0 * np.eye(4), B=np.zeros((4, 1)))
    with pytest.raises(s.synthesis.SynthesisError):
        syn.output_feedback(unstable, C=T.MEASUREMENT_3_77, u_max=2000)
    with pytest.raises(s.SettingsError, match="^C: expected 4 columns"):
        syn.output_feedback(s.QuarterCar(), u_max=2000, C=[[1, 1, 1]])
    with pytest.raises(s.SettingsError, match="^s_bound"):
        syn.output_feedback(s.QuarterCar(), C=T.MEASUREMENT_3_77, u_max=2000, s_bound=-1)
    with pytest.raises(s.SettingsError, match="^controller"):
        syn.analyze_output_feedback(s.QuarterCar(), np.zeros((1, 4)))


BAD_MEASUREMENTS = {
    "no rows": np.zeros((0, 4)),
    "ragged rows": [[1.0, 1.0], [1.0, 1.0, 1.0, 0.0]],
    "a 3-D array": np.ones((1, 1, 4)),
    "a NaN": [[1.0, np.nan, 1.0, 0.0]],
    "an infinity": [[1.0, np.inf, 1.0, 0.0]],
    "complex entries": np.array([[1.0, 1j, 1.0, 0.0]]),
    "None": None,
}


@pytest.mark.parametrize("C", list(BAD_MEASUREMENTS.values()), ids=list(BAD_MEASUREMENTS))
def test_a_bad_measurement_is_refused_naming_C_before_any_solve(C, nothing_computed):
    with pytest.raises(s.SettingsError, match="^C: "):
        syn.output_feedback(s.QuarterCar(), C=C, **LIMITS)
    with pytest.raises(s.ControllerError, match="^C: "):
        s.OutputFeedback(-np.eye(4), None, np.zeros((4, 1)), np.zeros((1, 4)), C=C)


def test_a_design_file_whose_controller_measures_nothing_is_refused(corollary_3_2):
    """A controller with no measurement (C of no rows) would be an open-loop law that only
    the core refuses, when simulated; its file is refused on reading."""
    import json

    from suspension.synthesis import design_file

    document = json.loads(corollary_3_2.to_json())
    law = document["design"]["K"]
    n_c = corollary_3_2.K.Ac.shape[0]
    law["C"] = design_file.encode(np.zeros((0, 4)))
    law["Bc"] = design_file.encode(np.zeros((n_c, 0)))
    with pytest.raises(s.DesignFileError, match="C: expected a measurement of at least one row"):
        syn.Design.from_json(json.dumps(document))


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
    a = syn.analyze_output_feedback(s.QuarterCar(), theorem_3_4.K, delay_max=5e-3, **LIMITS)
    assert a.theorem == "Theorem 3.3" and a.verified
    # Theorem 3.4's certificate maps onto one of Theorem 3.3 at its gamma; the analysis
    # solve is less accurate on this stiff loop (poles to -1e4 rad/s), see docs
    assert a.gamma == pytest.approx(theorem_3_4.gamma, rel=0.15)


def test_a_longer_delay_bound_costs_performance(theorem_3_4):
    longer = syn.output_feedback(s.QuarterCar(), delay_max=10e-3, **OF)
    assert longer.verified and longer.gamma > theorem_3_4.gamma
    assert longer.gamma == pytest.approx(T.TABLE_3_1[0.010], rel=0.03)


def test_theorem_3_4_steep_end_of_table_3_1_within_3_percent():
    """25 ms, where gamma turns steeply upward, with the reproduction's s_bound: within 3 %
    of the thesis and verified on the thesis's (3.63)/(3.64), whose M and N come from the
    reciprocally convex form that was solved (docs/reproduction.md)."""
    from suspension.experiments.chapter3 import OF_DELAYED

    d = syn.output_feedback(s.QuarterCar(), delay_max=25e-3, **OF_DELAYED)
    assert d.verified
    assert d.gamma == pytest.approx(T.TABLE_3_1[0.025], rel=0.03)
    assert {"(3.63) performance", "(3.64) performance"} <= set(d.verification.margins)
    assert d.certificate["Mb"].shape == d.certificate["Nb"].shape == (25, 8)


def test_theorem_3_4_on_another_car():
    car = s.QuarterCar(m_s=320, m_u=40, k_s=18000, k_t=200000, c_s=1000, c_t=10)
    d = syn.output_feedback(
        car, C=STROKE_AND_BODY_VELOCITY, u_max=1000, stroke_limit=0.1, delay_max=10e-3
    )
    assert d.verified and d.hinf_norm <= d.gamma
    assert d.delayed_hinf_norm[10e-3][0] <= d.gamma


def test_delayed_output_feedback_bad_input():
    with pytest.raises(s.SettingsError, match="^mu"):
        syn.output_feedback(
            s.QuarterCar(), u_max=2000, delay_max=5e-3, mu=1.5, C=T.MEASUREMENT_3_77
        )
    with pytest.raises(s.SettingsError, match="^theta_r"):
        syn.output_feedback(
            s.QuarterCar(), u_max=2000, delay_max=5e-3, theta_r=0, C=T.MEASUREMENT_3_77
        )
    with pytest.raises(s.SettingsError, match="^delay_max"):
        syn.output_feedback(s.QuarterCar(), u_max=2000, delay_max=-5e-3, C=T.MEASUREMENT_3_77)
