"""Roads: the bump (3.41), the sine sum (5.30), white-noise roads with the PSD (3.82), the
thesis's noise convention, seeds and tracks (a road as the signal a plant reads: test_plants)."""

import math

import numpy as np
import pytest

import suspension as s
from suspension import roads


def test_sine_sum_road_of_5_30():
    res = s.simulate(s.QuarterCar(), s.Passive(), roads.SineSum(), 1.0)
    t = res.t
    expected = (
        0.0254 * 2 * math.pi * np.cos(2 * math.pi * t)
        + 0.005 * 10.5 * math.pi * np.cos(10.5 * math.pi * t)
        + 0.001 * 21.5 * math.pi * np.cos(21.5 * math.pi * t)
    )
    np.testing.assert_allclose(res.w[:, 0], expected, atol=1e-12)


def test_white_noise_road_has_the_psd_of_3_82():
    from scipy.signal import welch

    road = roads.RandomRoad(roads.thesis_grade("C"), 25, seed=4)
    res = s.simulate(s.QuarterCar(), s.Passive(), road, 200.0, record_every=1)
    f, p = welch(res.w[:, 0], fs=1000.0, nperseg=4096)
    band = (f > 1) & (f < 40)
    expected = 4 * math.pi**2 * 64e-6 * 0.1**2 * 25 / 3.6
    assert road.velocity_psd() == pytest.approx(expected)
    assert abs(np.mean(p[band]) / expected - 1) < 0.05


def test_thesis_noise_convention_scales_by_sqrt_2_ts():
    road = roads.RandomRoad(256e-6, 35, seed=9)
    a = s.simulate(s.QuarterCar(), s.Passive(), road, 20.0)
    b = s.simulate(s.QuarterCar(), s.Passive(), roads.RandomRoad(256e-6, 35, 9, "thesis"), 20.0)
    np.testing.assert_allclose(b.w, a.w * math.sqrt(2e-3), rtol=1e-12, atol=1e-15)


def test_random_roads_are_deterministic_per_seed():
    car, road = s.HalfCar(), roads.RandomRoad(64e-6, 25, seed=1)
    a = s.simulate(car, s.Passive(), road, 5.0)
    b = s.simulate(car, s.Passive(), road, 5.0)
    c = s.simulate(car, s.Passive(), road.with_seed(2), 5.0)
    assert np.array_equal(a.z1, b.z1)
    assert not np.array_equal(a.z1, c.z1)
    lag = round(2.8 / (25 / 3.6) / 1e-3)
    # same track: the rear wheel's road is the front's shifted by the wheelbase (to the
    # step-mean of the held samples, since the lag is not a whole number of samples)
    d_front = np.cumsum(a.w[:, 0]) * 1e-3
    d_rear = np.cumsum(a.w[:, 1]) * 1e-3
    assert np.max(np.abs(d_rear[lag + 1 :] - d_front[1:-lag])) < 0.02 * np.max(np.abs(d_front))


def test_full_car_tracks():
    car = s.FullCar()
    same = s.simulate(car, s.Passive(), roads.RandomRoad(64e-6, 40, seed=3), 3.0)
    assert np.max(np.abs(same.z1[:, 2])) < 1e-9  # identical left and right: no roll
    own = s.simulate(
        car, s.Passive(), roads.RandomRoad(64e-6, 40, seed=3, independent_tracks=True), 3.0
    )
    assert np.max(np.abs(own.z1[:, 2])) > 1e-3
    spatial_road = roads.SpatialRandomRoad(64e-6, 40, seed=3)
    spatial = s.simulate(car, s.Passive(), spatial_road, 3.0)
    # the simulator reads the road's own signal: the recorded w is road.signal at the steps
    np.testing.assert_allclose(spatial.w, spatial_road.signal(spatial.t, car), atol=1e-12)
    assert np.max(np.abs(spatial.z1[:, 2])) < 1e-9  # one track: no roll
    bump = s.simulate(car, s.Passive(), roads.Bump(0.05, 3, 20), 3.0, stroke_limit=0.1)
    assert bump.w.shape == (3001, 4)  # road displacement under each wheel
    assert np.max(bump.w) == pytest.approx(0.05, rel=1e-6)
