"""Analysis helpers beside the LMI bounds: the ISO 2631-1 W_k weighting and the exact delayed
frequency responses."""

import numpy as np
import pytest

import suspension as s
from suspension import roads
from suspension import thesis as T
from suspension.analysis import (
    frequency_response_peak,
    iso2631_wk,
    state_feedback_hinf_norm,
    weighted_rms,
)
from suspension.controllers import StateFeedback
from suspension.models import QuarterCar
from suspension.synthesis import state_feedback

# ISO 2631-1:1997 Table 3, W_k x 1000 at one-third-octave band centres
ISO_TABLE_3 = {0.5: 418, 1.0: 482, 2.0: 531, 5.0: 1039, 8.0: 1036, 10.0: 988, 31.5: 405, 63.0: 186}


def test_wk_matches_the_iso_table():
    f = np.array(list(ISO_TABLE_3))
    np.testing.assert_allclose(iso2631_wk(f) * 1000, list(ISO_TABLE_3.values()), rtol=0.01)


def test_weighted_rms_of_sines():
    t = np.arange(0, 20, 1e-3)
    for f, w in ((1.0, 0.482), (5.0, 1.039), (31.5, 0.405)):
        acc = np.sin(2 * np.pi * f * t)
        # after the filter's start-up, the RMS of a sine is its weight / sqrt(2)
        assert weighted_rms(t[5000:], acc[5000:]) == pytest.approx(w / np.sqrt(2), rel=0.03)


def test_delayed_spectral_abscissa_matches_the_scalar_delay_equation():
    """x' = -x(t - tau) is stable iff tau < pi/2; at tau = 1 its rightmost roots are the
    Lambert-W roots -0.31813 +- 1.33724j."""
    from suspension.analysis import delayed_spectral_abscissa

    assert delayed_spectral_abscissa([[0.0]], [[-1.0]], 1.0) == pytest.approx(-0.318132, abs=1e-5)
    assert (
        delayed_spectral_abscissa([[0.0]], [[-1.0]], 1.5)
        < 0
        < delayed_spectral_abscissa([[0.0]], [[-1.0]], 1.6)
    )
    # no delay: the eigenvalues of A0 + Ad
    a0, ad = np.array([[0.0, 1.0], [-4.0, -0.4]]), np.array([[0.0, 0.0], [0.0, -0.6]])
    assert delayed_spectral_abscissa(a0, ad, 0.0) == pytest.approx(-0.5)


def test_delayed_loop_stability_of_a_state_feedback_under_growing_delay():
    """A stiff state feedback on the quarter car is stable without delay and loses stability
    once the delay is long enough; the verdict does not depend on the discretisation."""
    from suspension.analysis import delayed_closed_loop, delayed_loop_is_stable
    from suspension.analysis import delayed_spectral_abscissa as abscissa

    ss = QuarterCar().state_space(0.08)
    K = state_feedback(QuarterCar(), u_max=1500, stroke_limit=0.08).K
    loop = StateFeedback(K)
    assert delayed_loop_is_stable(ss, loop, 0.0)
    a0, ad, *_ = delayed_closed_loop(ss, loop)
    values = [abscissa(a0, ad, d) for d in (0.001, 0.01, 0.1, 0.5)]
    assert max(values[:3]) < 0 < values[-1]
    assert not delayed_loop_is_stable(ss, StateFeedback(10 * K), 0.05)  # stiffer: sooner
    for d in (0.001, 0.05, 0.5):
        assert abscissa(a0, ad, d, nodes=30) == pytest.approx(
            abscissa(a0, ad, d, nodes=60), abs=1e-6
        )


# ------------------------------------------------------- delayed frequency responses


def test_frequency_response_without_delay_matches_python_control():
    from suspension.analysis import frequency_response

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


def test_the_batched_frequency_response_is_each_frequency_solved_alone():
    """All frequencies in one batched solve: each is the solve of its own (jw I - A0 - Ad
    e^{-jwd}) x = B1, to rounding, with the closed loop's outputs or given rows."""
    from suspension.analysis import frequency_response

    ss = s.QuarterCar().state_space(0.08)
    ctrl = s.StateFeedback(T.K_4_33)
    omega, delay = np.logspace(-1, 2, 9), 0.015
    rows = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, -1.0]])
    for output in (None, rows):
        batched = frequency_response(ss, ctrl, omega, delay=delay, output=output)
        assert batched.shape == (len(omega), 1 if output is None else 2, 1)
        for w, response in zip(omega, batched, strict=True):
            e = np.exp(-1j * w * delay)  # the command u(t - d) = K x(t - d)
            x = np.linalg.solve(1j * w * np.eye(4) - ss.A - ss.B @ T.K_4_33 * e, ss.B1)
            c = ss.C1 + ss.D1 @ T.K_4_33 * e if output is None else rows
            np.testing.assert_allclose(response, c @ x, rtol=1e-12)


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
