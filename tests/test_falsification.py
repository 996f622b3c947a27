"""The hard inputs of suspension.falsification: the time-reversed impulse response reaches the
largest output any input of the budget can give, sqrt(w_max c Wc(T) c^T) (the finite-horizon
controllability Gramian, computed here with scipy), and the energies and scalings are exact."""

import math

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

import suspension as s
from suspension import falsification as F
from suspension import synthesis as syn

QUARTER = s.QuarterCar()
Z_MAX = 0.1


@pytest.fixture(scope="module")
def design():
    return syn.state_feedback(QUARTER, u_max=1000.0, stroke_limit=Z_MAX)


def gramian(a, b1, horizon):
    """Wc(T) = int_0^T e^{A s} B1 B1^T e^{A^T s} ds, by scipy's adaptive quadrature."""

    def integrand(t):
        e = scipy.linalg.expm(a * t) @ b1
        return e @ e.T

    return scipy.integrate.quad_vec(integrand, 0.0, horizon, epsabs=1e-14, epsrel=1e-12)[0]


def test_the_worst_peak_input_reaches_the_gramian_bound(design):
    """max over ||w||_2^2 <= w_max of y(T) is sqrt(w_max c Wc(T) c^T), and the time-reversed
    impulse response scaled to w_max attains it in the simulator (to its discretisation
    error, about 1e-6 here: the basis of falsification.TOLERANCE)."""
    ss = QUARTER.state_space(Z_MAX)
    a = ss.A + ss.B @ design.K
    scenario = F.scenarios(design)[0]
    t, responses = F.impulse_responses(design, scenario, F.HORIZON)
    inputs = F.worst_peak_inputs(design, t, responses)
    wc = gramian(a, ss.B1, F.HORIZON)
    budget = F.disturbance_budget(design)
    # Corollary 4.2 bounds the command u = K x (the applied force of a fault design)
    rows = {"stroke_ratio": ss.C2[0], "tyre_load_ratio": ss.C2[1], "commanded_force": design.K[0]}
    assert [h.name for h in inputs] == [f"worst {n} at T = 3 s" for n in rows]
    for hard, c in zip(inputs, rows.values()):
        bound = math.sqrt(budget * c @ wc @ c)
        assert hard.energy == pytest.approx(budget, rel=1e-12)
        run = F.run_scenario(design, scenario, hard, F.HORIZON + 0.5)
        name = hard.name.split()[1]
        group = "u" if name == "commanded_force" else "z2"
        trace = getattr(run, group)[:, run.names[group].index(name)]
        assert abs(trace[np.searchsorted(run.t, F.HORIZON)]) == pytest.approx(bound, rel=1e-5)
        assert np.max(np.abs(trace)) <= bound * (1 + 1e-5)  # no time does better


def test_the_sinusoid_sits_at_the_peak_of_the_loop(design):
    scenario = F.scenarios(design)[0]
    sinusoid = F.peak_sinusoid(design, scenario)
    peak, omega = s.analysis.frequency_response_peak(QUARTER, s.StateFeedback(design.K))
    assert sinusoid.name == f"sinusoid at {omega:.4g} rad/s"
    assert sinusoid.energy == pytest.approx(F.disturbance_budget(design), rel=1e-12)
    duration = sinusoid.t[-1] + F.TAIL
    run = F.run_scenario(design, scenario, sinusoid, duration)
    ratio = math.sqrt(F.piecewise_linear_energy(run.t, run.z1) / sinusoid.energy)
    # no input exceeds the norm; the 10 s sinusoid comes within its start-up transient of it
    assert 0.95 * peak < ratio <= peak * (1 + 1e-6)


def test_piecewise_linear_energy_is_exact():
    t = np.linspace(0.0, 2.0, 5)
    w = 3.0 * t  # int_0^2 9 t^2 dt = 24
    assert F.piecewise_linear_energy(t, w) == pytest.approx(24.0, rel=1e-14)
    two = np.stack([w, 2 * w], axis=1)
    assert F.piecewise_linear_energy(t, two) == pytest.approx(5 * 24.0, rel=1e-14)
    hard = F.HardInput("ramp", t, two).scaled_to(1.5)
    assert hard.energy == pytest.approx(1.5, rel=1e-14)


def test_a_silent_input_and_a_bad_tolerance_are_refused(design):
    with pytest.raises(s.SettingsError, match="^w: the input 'flat' has no energy"):
        F.HardInput("flat", np.linspace(0, 1, 3), np.zeros((3, 1))).scaled_to(1.0)
    with pytest.raises(s.SettingsError, match="^tolerance"):
        F.falsify(design, tolerance=-0.1)


def test_the_configurations_cover_the_delay_interval_and_the_modes():
    delays = dict(delay_min=2e-3, delay_max=6e-3, stroke_limit=Z_MAX)
    d = syn.delay_partitioned_state_feedback(QUARTER, **delays)
    names = [sc.name for sc in F.scenarios(d)]
    assert {"nominal plant, delay 6 ms, no fault", "nominal plant, delay 2 ms, no fault"} <= set(
        names
    )
    assert any("triangle 2-6 ms, rate 0.5" in n for n in names)
    profile = F.VaryingDelay("triangle", 2e-3, 6e-3, 0.5).profile(1.0)
    values = np.asarray(profile.values)
    assert values.min() == pytest.approx(2e-3) and values.max() == pytest.approx(6e-3)
    assert np.max(np.abs(np.diff(values) / np.diff(profile.t))) <= 0.5 * (1 + 1e-9)
