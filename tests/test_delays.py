"""Actuator delays, in seconds: what the actuator applies and when."""

import numpy as np
import pytest

import suspension as s
from suspension import delays, roads

K_S = np.array([[-26.1, 3888.6, -5262.0, -200.3]])  # (4.33)
X0 = np.array([0.01, 0.0, 0.0, 0.0])  # a stroke at t = 0, so the law commands a force at once


@pytest.mark.parametrize("delay", [delays.Constant(0.02), 0.02, np.float64(0.02), np.int64(0)])
def test_a_constant_delay_holds_every_force_back_for_its_length(delay):
    res = s.simulate(s.QuarterCar(), s.StateFeedback(K_S), None, 0.1, x0=X0, delay=delay)
    length = float(getattr(delay, "delay", delay))
    before = res.t < length - 1e-12
    assert np.all(res.u_applied[before] == 0)
    assert np.all(res.u[:, 0] != 0)  # the command was there from the start
    # from the delay on, the applied force is the command of `length` earlier
    lag = round(length / 1e-3)
    np.testing.assert_allclose(res.u_applied[lag:, 0], res.u[: len(res.t) - lag, 0], rtol=1e-12)


def test_the_delay_profiles_are_in_seconds():
    t = np.linspace(0, 2, 2001)
    profile = delays.Sinusoidal(1e-3, 4e-3, 1, absolute=True)  # Section 3.2.3, 1-5 ms
    table = delays.Sampled(t, 1e-3 + 4e-3 * np.abs(np.sin(t)))
    bump = roads.Bump(0.06, 5, 30)
    a = s.simulate(s.QuarterCar(), s.StateFeedback(K_S), bump, 2.0, delay=profile)
    b = s.simulate(s.QuarterCar(), s.StateFeedback(K_S), bump, 2.0, delay=table)
    assert a.rms()["body_acceleration"] == pytest.approx(b.rms()["body_acceleration"], 1e-6)
    with pytest.raises(s.DelayError, match="above its delay_max"):
        s.simulate(s.QuarterCar(), None, bump, 1.0, delay=delays.Constant(0.02, delay_max=0.01))
    with pytest.raises(s.DelayError, match="^delay: expected None, a delay in s"):
        s.simulate(s.QuarterCar(), None, bump, 1.0, delay="20 ms")
