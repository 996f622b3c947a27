"""Parallel batches: determinism across thread counts, per-run seeds, per-run parameters."""

import numpy as np
import pytest

import suspension as s
from suspension import delays, roads

K_S = np.array([[-26.1, 3888.6, -5262.0, -200.3]])


def batch(threads, **kw):
    return s.simulate_batch(
        s.QuarterCar(),
        s.StateFeedback(K_S),
        roads.RandomRoad(256e-6, 25, seed=7),
        20.0,
        delay=delays.Sinusoidal(1e-3, 4e-3, 1, absolute=True),
        n_runs=8,
        threads=threads,
        record_every=10,
        **kw,
    )


def test_results_are_bitwise_identical_for_one_and_two_threads():
    one, two = batch(1), batch(2)
    assert len(one) == len(two) == 8
    for a, b in zip(one, two):
        for name in ("t", "x", "z1", "z2", "u", "u_applied", "w"):
            assert np.array_equal(getattr(a, name), getattr(b, name))
        assert a.rms() == b.rms() and a.peak() == b.peak()
    # the runs differ from each other
    assert one[0].rms() != one[1].rms()


def test_run_i_is_the_single_run_with_the_derived_seed():
    results = batch(2)
    road = roads.RandomRoad(256e-6, 25, seed=s.batch_seed(7, 3))
    single = s.simulate(
        s.QuarterCar(),
        s.StateFeedback(K_S),
        road,
        20.0,
        delay=delays.Sinusoidal(1e-3, 4e-3, 1, absolute=True),
        record_every=10,
    )
    assert np.array_equal(results[3].z1, single.z1)


def test_per_run_models_and_controllers():
    masses = [900.0, 973.0, 1050.0]
    controllers = [s.Passive(), s.StateFeedback(K_S), s.StateFeedback(K_S)]
    results = s.simulate_batch(
        [s.QuarterCar(m_s=m) for m in masses],
        controllers,
        roads.Bump(0.06, 5, 30),
        3.0,
        threads=2,
    )
    for m, ctrl, r in zip(masses, controllers, results):
        single = s.simulate(s.QuarterCar(m_s=m), ctrl, roads.Bump(0.06, 5, 30), 3.0)
        assert r.rms() == single.rms()
    assert results[1].peak()["body_acceleration"] < results[0].peak()["body_acceleration"]
    assert results[0].t.shape == (0,)  # statistics only by default


def test_progress_and_failed_runs():
    seen = []
    unstable = s.StateFeedback([[0.0, 0.0, 5.0e4, 0.0]])
    results = s.simulate_batch(
        s.QuarterCar(),
        [s.Passive(), unstable, s.Passive()],
        roads.Bump(0.06, 5, 30),
        3.0,
        errors="return",
        progress=lambda done, total: seen.append((done, total)),
    )
    assert isinstance(results[1], s.SimulationError)
    assert results[0].rms() == results[2].rms()
    assert seen[-1] == (3, 3)
    with pytest.raises(s.SimulationError, match="^run 1: the closed loop diverged"):
        s.simulate_batch(s.QuarterCar(), [s.Passive(), unstable], roads.Bump(), 3.0)


def test_batch_argument_errors():
    with pytest.raises(s.SettingsError, match="different lengths"):
        s.simulate_batch([s.QuarterCar()] * 2, [s.Passive()] * 3, roads.Bump(), 1.0)
    with pytest.raises(s.SettingsError, match="^threads"):
        s.simulate_batch(s.QuarterCar(), s.Passive(), roads.Bump(), 1.0, threads=-1)
    with pytest.raises(s.SettingsError, match="^plant"):
        s.simulate_batch("quarter", s.Passive(), roads.Bump(), 1.0)
    with pytest.raises(s.SettingsError, match="^road: expected 2 entries"):
        s.simulate_batch(s.QuarterCar(), s.Passive(), [roads.Bump()], 1.0, n_runs=2)


def test_fault_paths_are_seeded_per_run():
    from suspension import thesis as T

    faults = s.MarkovFaults(T.GENERATOR_4_4, T.MODES_4_35, seed=3, effectiveness="uniform")
    kw = dict(n_runs=4, record_every=50, faults=faults)
    one = s.simulate_batch(
        s.QuarterCar(), s.ModeFeedback(T.K_4_35), roads.Bump(), 10.0, threads=1, **kw
    )
    two = s.simulate_batch(
        s.QuarterCar(), s.ModeFeedback(T.K_4_35), roads.Bump(), 10.0, threads=2, **kw
    )
    for a, b in zip(one, two):
        assert np.array_equal(a.mode, b.mode) and np.array_equal(a.effectiveness, b.effectiveness)
    assert not np.array_equal(one[0].mode, one[1].mode)
    single = s.simulate(
        s.QuarterCar(),
        s.ModeFeedback(T.K_4_35),
        roads.Bump(),
        10.0,
        record_every=50,
        faults=faults.with_seed(s.batch_seed(3, 2)),
    )
    assert np.array_equal(single.z1, one[2].z1)


def test_tqdm_progress_bar(capsys):
    results = s.simulate_batch(s.QuarterCar(), None, roads.Bump(), 2.0, n_runs=3, progress=True)
    assert len(results) == 3
    assert "3/3" in capsys.readouterr().err


@pytest.mark.parametrize("method", ["exact", "rk4"])
@pytest.mark.parametrize("model", [s.QuarterCar(), s.HalfCar(), s.FullCar()])
def test_lanes_give_the_bits_of_each_run_alone(model, method):
    # Monte Carlo over road seeds: 11 runs, a group of eight and one of three (crates/susp-core
    # /tests/lanes.rs compares both kernels with the general stepper)
    shape = (len(model.input_names), len(model.state_names))
    gain = K_S if model.kind == "quarter" else np.full(shape, -20.0)
    kw = dict(
        n_runs=11,
        delay=delays.Sinusoidal(1e-3, 4e-3, 3, absolute=True),
        method=method,
        record_every=7,
        threads=2,
    )
    road = roads.RandomRoad(256e-6, 25, seed=5)
    lanes = s.simulate_batch(model, s.StateFeedback(gain), road, 2.0, **kw)
    alone = s.simulate_batch(model, s.StateFeedback(gain), road, 2.0, lanes=False, **kw)
    single = s.simulate(
        model,
        s.StateFeedback(gain),
        road.with_seed(s.batch_seed(5, 9)),
        2.0,
        delay=delays.Sinusoidal(1e-3, 4e-3, 3, absolute=True),
        method=method,
        record_every=7,
    )
    for a, b in zip(lanes, alone):
        for name in ("t", "x", "z1", "z2", "u", "u_applied", "w"):
            assert getattr(a, name).tobytes() == getattr(b, name).tobytes()
        assert a.rms() == b.rms() and a.peak() == b.peak()
    assert lanes[9].z1.tobytes() == single.z1.tobytes()
    assert lanes[0].rms() != lanes[1].rms()


def test_lanes_argument_is_checked():
    with pytest.raises(s.SettingsError, match="^lanes"):
        s.simulate_batch(s.QuarterCar(), s.Passive(), roads.Bump(), 1.0, lanes="yes")


def test_roads_are_reseeded_without_building_a_road_per_run(monkeypatch):
    road = roads.RandomRoad(256e-6, 25, seed=7)
    specs = []
    spec = roads.RandomRoad._spec
    monkeypatch.setattr(roads.RandomRoad, "_spec", lambda self: specs.append(1) or spec(self))
    monkeypatch.setattr(
        roads.RandomRoad, "with_seed", lambda self, seed: pytest.fail("a road built per run")
    )
    batch = s.simulate_batch(s.QuarterCar(), s.StateFeedback(K_S), road, 1.0, n_runs=20)
    assert len(specs) == 1
    assert batch.seeds == tuple(s.batch_seed(7, i) for i in range(20))


def test_per_run_roads_of_mixed_kinds_draw_their_own_seeds():
    per_run = [
        roads.RandomRoad(256e-6, 25, seed=7),
        roads.Bump(0.06, 5, 30),
        roads.SpatialRandomRoad(256e-6, 25, seed=5),
        roads.RandomRoad(256e-6, 25, seed=7),
    ]
    batch = s.simulate_batch(s.QuarterCar(), s.StateFeedback(K_S), per_run, 2.0, first_run=3)
    expected = (s.batch_seed(7, 3), None, s.batch_seed(5, 5), s.batch_seed(7, 6))
    assert batch.seeds == expected
    for i, road in enumerate(per_run):
        seeded = road if expected[i] is None else road.with_seed(expected[i])
        single = s.simulate(s.QuarterCar(), s.StateFeedback(K_S), seeded, 2.0)
        assert batch[i].rms("x") == single.rms("x")
    unseeded = s.simulate_batch(s.QuarterCar(), None, per_run, 2.0, seed_runs=False)
    assert unseeded.seeds == (7, None, 5, 7)
    assert unseeded[0].rms() == unseeded[3].rms()


def test_run_indices_beyond_two_to_the_64_are_refused():
    with pytest.raises(s.SettingsError, match="^first_run: expected run indices below 2"):
        s.simulate_batch(
            s.QuarterCar(), None, roads.RandomRoad(256e-6, 25), 1.0, n_runs=2, first_run=2**64 - 1
        )
