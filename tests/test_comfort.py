"""The ISO 2631-1 W_k weighted RMS streamed by the simulator (``wk_output``) against the same
weighting of the stored trace (``comfort.weighted_rms``)."""

import numpy as np
import pytest

import suspension as s
from suspension import synthesis
from suspension.comfort import discrete_wk, weighted_rms
from suspension.roads import RandomRoad, thesis_grade

ROAD = RandomRoad(thesis_grade("C"), 25.0, seed=4, convention="thesis")


def _streamed(result):
    (value,) = result.rms("wk").values()
    return value


@pytest.mark.parametrize("method", ["rk4", "exact"])
def test_the_streamed_weighted_rms_is_the_traces(method):
    car = s.QuarterCar()
    law = s.StateFeedback(synthesis.state_feedback(car, u_max=1500, stroke_limit=0.08).K)
    r = s.simulate(car, law, ROAD, 5.0, delay=0.01, wk_output=0, method=method)
    assert list(r.rms("wk")) == ["wk_body_acceleration"]
    assert _streamed(r) == pytest.approx(weighted_rms(r.t, r.z1[:, 0]), rel=1e-12)
    assert _streamed(r) < r.rms("z1")["body_acceleration"]  # W_k attenuates this road
    plain = s.simulate(car, law, ROAD, 5.0, delay=0.01, method=method)
    assert plain.rms("wk") == {}
    assert plain.rms() == r.rms()  # the other statistics are untouched


def test_a_half_car_weighs_its_heave_and_batches_agree_in_lanes_and_without():
    car = s.HalfCar()
    r = s.simulate(car, s.Passive(), ROAD, 3.0, wk_output=0)
    assert _streamed(r) == pytest.approx(weighted_rms(r.t, r.z1[:, 0]), rel=1e-12)
    pitch = s.simulate(car, s.Passive(), ROAD, 3.0, wk_output=1, record_every=0)
    assert list(pitch.rms("wk")) == ["wk_pitch_acceleration"]
    batches = [
        s.simulate_batch(car, s.Passive(), ROAD, 3.0, n_runs=5, wk_output=0, lanes=lanes)
        for lanes in (True, False)
    ]
    columns = [b.to_frame(("wk",))["rms_wk_heave_acceleration"].to_numpy() for b in batches]
    assert np.array_equal(columns[0], columns[1]) and columns[0].shape == (5,)
    assert columns[0][0] == pytest.approx(_streamed(batches[0][0]), rel=0)


def test_the_weighted_statistic_survives_save_and_load(tmp_path):
    r = s.simulate(s.QuarterCar(), s.Passive(), ROAD, 2.0, wk_output=0)
    path = tmp_path / "run.npz"
    r.save(path)
    assert s.SimulationResult.load(path).rms("wk") == r.rms("wk")
    with pytest.raises(s.SettingsError, match="^groups: 'wk'"):
        r.to_frame(("wk",))


@pytest.mark.parametrize("bad", [1, -1, "0", True, 0.0])
def test_a_bad_wk_output_is_named(bad):
    with pytest.raises(s.SettingsError, match="^wk_output"):
        s.simulate(s.QuarterCar(), s.Passive(), ROAD, 1.0, wk_output=bad)


def test_the_discretised_weighting_is_computed_once_per_step_and_read_only():
    assert discrete_wk(1e-3) is discrete_wk(1e-3)
    assert discrete_wk(1e-3).shape == (4, 6)
    with pytest.raises(ValueError):
        discrete_wk(1e-3)[0, 0] = 2.0


@pytest.mark.parametrize("dt", [1e-3, 1e-4, 2e-5])
def test_the_discretised_weighting_is_the_bilinear_map_of_the_analog_poles_and_zeros(dt):
    """The sections vanish at (2 fs + s)/(2 fs - s) of each analog zero and pole of W_k, found
    in closed form from ISO 2631-1's parameters, to 1e-12 of their terms' size: the
    discretisation is well conditioned (through the degree-8 transfer function's coefficients
    its poles were off by 2e-5 relative at 1 kHz and by 1e-2 at 10 kHz)."""
    w = {k: 2 * np.pi * f for k, f in dict(f1=0.4, f2=100.0, f4=12.5, f5=2.37, f6=3.35).items()}

    def quadratic(w0, q):  # the roots of s^2 + (w0 / q) s + w0^2
        return list(np.roots([1.0, w0 / q, w0**2]))

    poles = quadratic(w["f1"], 1 / np.sqrt(2)) + quadratic(w["f2"], 1 / np.sqrt(2))
    poles += quadratic(w["f4"], 0.63) + quadratic(w["f6"], 0.91)
    zeros = [0.0, 0.0, -2 * np.pi * 12.5] + quadratic(w["f5"], 0.91)
    sections = discrete_wk(dt)
    for analog, part in ((poles, sections[:, 3:]), (zeros, sections[:, :3])):
        for s_root in analog:
            z = (2 / dt + s_root) / (2 / dt - s_root)
            terms = part * np.array([z**2, z, 1.0])
            residual = np.abs(terms.sum(axis=1)) / np.abs(terms).sum(axis=1)
            assert residual.min() <= 1e-12, (s_root, residual.min())


@pytest.mark.parametrize("dt", [1e-3, 1e-4, 2e-5])
def test_the_discretised_weighting_has_the_analog_gain_up_to_the_bilinear_warping(dt):
    """From 0.1 to 20 Hz the discrete W_k's gain is the analog's within the bilinear
    transform's frequency warping, about (pi f dt)^2 / 3 (the former route through the
    polynomial coefficients was 0.9 % off at 1 kHz and useless at 10 kHz)."""
    from scipy import signal

    from suspension.comfort import iso2631_wk

    f = np.geomspace(0.1, 20.0, 60)
    _, h = signal.sosfreqz(discrete_wk(dt), worN=f, fs=1 / dt)
    assert np.max(np.abs(np.abs(h) / iso2631_wk(f) - 1)) < (np.pi * 20.0 * dt) ** 2
