"""A batch's table and summary: one row per run with its seeds and statistics, the summary
equal to numpy's statistics of the runs' own RMS and peaks; a run's traces as a table."""

import pickle

import numpy as np
import pandas as pd
import pytest

import suspension as s
from suspension import roads
from suspension import thesis as T

ROAD = roads.RandomRoad(256e-6, 72.0, seed=11)


@pytest.fixture(scope="module")
def batch():
    return s.simulate_batch(s.QuarterCar(), s.StateFeedback(T.K_4_33), ROAD, 2.0, n_runs=40)


def test_a_batch_is_a_sequence_of_runs_with_their_seeds(batch):
    assert len(batch) == 40 and isinstance(batch[3], s.SimulationResult)
    assert [r.rms() for r in batch[:2]] == [batch[0].rms(), batch[1].rms()]
    assert batch.seeds == tuple(s.batch_seed(11, i) for i in range(40))
    assert batch.fault_seeds == (None,) * 40
    assert batch.failed == {}


def test_the_summary_is_numpys_statistics_of_the_runs(batch):
    summary = batch.summary()
    for statistic in ("rms", "peak"):
        for channel in batch[0].rms():
            values = np.array([getattr(r, statistic)()[channel] for r in batch])
            row = summary.loc[(statistic, channel)]
            assert row["runs"] == 40
            assert row["mean"] == pytest.approx(np.mean(values), rel=1e-12)
            assert row["std"] == pytest.approx(np.std(values, ddof=1), rel=1e-12)
            for q, label in ((0.05, "5%"), (0.5, "50%"), (0.95, "95%")):
                assert row[label] == pytest.approx(np.quantile(values, q), rel=1e-12)
    assert summary.loc[("rms", "body_acceleration"), "std"] > 0  # the roads differ


def test_the_table_has_one_row_per_run(batch):
    frame = batch.to_frame()
    assert list(frame.index) == list(range(40)) and frame.index.name == "run"
    assert list(frame["seed"]) == list(batch.seeds)
    assert frame["fault_seed"].isna().all() and (frame["error"] == "").all()
    for i in (0, 17):
        for channel, value in batch[i].rms().items():
            assert frame.loc[i, f"rms_{channel}"] == value
        for channel, value in batch[i].peak_time().items():
            assert frame.loc[i, f"peak_time_{channel}"] == value
    states = batch.to_frame("x")
    assert set(states.columns) >= {"rms_suspension_stroke", "mean_unsprung_velocity"}


def test_failed_runs_are_rows_with_their_error_and_out_of_the_summary():
    unstable = s.StateFeedback([[0.0, 0.0, 5.0e4, 0.0]])
    batch = s.simulate_batch(
        s.QuarterCar(), [s.Passive(), unstable, s.Passive()], roads.Bump(), 3.0, errors="return"
    )
    assert list(batch.failed) == [1] and "diverged" in str(batch.failed[1])
    frame = batch.to_frame()
    assert "diverged" in frame.loc[1, "error"] and np.isnan(frame.loc[1, "rms_commanded_force"])
    assert frame.loc[0, "rms_commanded_force"] == 0.0
    assert (batch.summary()["runs"] == 2).all()


def test_a_runs_traces_as_a_table():
    run = s.simulate(s.QuarterCar(), s.StateFeedback(T.K_4_33), roads.Bump(), 1.0)
    frame = run.to_frame()
    assert frame.index.name == "t" and np.array_equal(frame.index, run.t)
    assert np.array_equal(frame["body_acceleration"], run.z1[:, 0])
    assert np.array_equal(frame["applied_force"], run.u_applied[:, 0])
    assert list(run.to_frame(["x"]).columns) == list(run.names["x"])
    with pytest.raises(s.SettingsError, match="^groups"):
        run.to_frame("bogus")
    assert isinstance(frame, pd.DataFrame)


def test_statistics_only_runs_are_kept_as_columns_equal_to_the_recorded_runs(batch):
    recorded = s.simulate_batch(
        s.QuarterCar(), s.StateFeedback(T.K_4_33), ROAD, 2.0, n_runs=40, record_every=500
    )
    assert recorded[0].t.size > 0 and batch[0].t.size == 0
    assert compact(batch) and not compact(recorded)  # columns of statistics, runs with traces
    pd.testing.assert_frame_equal(batch.to_frame("x"), recorded.to_frame("x"))
    pd.testing.assert_frame_equal(batch.summary(), recorded.summary())
    for i in (0, 39, -1):
        assert batch[i].peak_time() == recorded[i].peak_time()
        assert batch[i].mean("w") == recorded[i].mean("w")
    with pytest.raises(IndexError):
        batch[40]


def compact(batch, width: int = 10) -> bool:
    """Whether ``batch`` pickles to well under a kilobyte a run: four sums of each of the
    ``width`` channels (quarter car: 4 states, 1 + 2 outputs, force, applied force, road),
    seeds and a share of the rest, as statistics-only runs are kept."""
    return len(pickle.dumps(batch)) / len(batch) < 32 * width + 200


def test_a_statistics_only_batch_takes_well_under_a_kilobyte_per_run(batch):
    per_run = len(pickle.dumps(batch)) / len(batch)
    assert compact(batch), per_run
    assert len(pickle.dumps(batch[0])) > 3 * per_run  # one run as an object


def test_parts_of_a_batch_concatenate_to_the_whole():
    unstable = s.StateFeedback([[0.0, 0.0, 5.0e4, 0.0]])
    laws = [s.Passive(), unstable, s.StateFeedback(T.K_4_33), unstable, unstable, s.Passive()]
    car, kw = s.QuarterCar(), dict(duration=3.0, errors="return")
    whole = s.simulate_batch(car, laws, ROAD, n_runs=6, **kw)
    parts = [
        s.simulate_batch(car, laws[a:b], ROAD, n_runs=b - a, first_run=a, **kw)
        for a, b in ((0, 2), (2, 3), (3, 5), (5, 6))  # (3, 5): every run of the part fails
    ]
    joined = s.BatchResult.concatenate(parts)
    assert list(joined.failed) == [1, 3, 4]
    pd.testing.assert_frame_equal(joined.to_frame(), whole.to_frame())
    assert joined[5].rms() == whole[5].rms() and joined.seeds == whole.seeds


def test_runs_of_different_plants_stay_objects_in_one_batch():
    plants = [s.QuarterCar(), s.HalfCar()]
    batch = s.simulate_batch(plants, s.Passive(), roads.Bump(), 1.0)
    assert "commanded_front_force" in batch[1].rms() and "commanded_force" in batch[0].rms()
    frame = batch.to_frame()  # the first run's channels; NaN where the second has none
    assert frame.loc[0, "rms_commanded_force"] == batch[0].rms()["commanded_force"]
    assert np.isnan(frame.loc[1, "rms_commanded_force"])


def test_a_statistics_only_batch_builds_no_result_per_run(monkeypatch):
    built = []
    from_native = s.SimulationResult.from_native.__func__
    monkeypatch.setattr(
        s.SimulationResult,
        "from_native",
        classmethod(lambda cls, *a, **kw: built.append(1) or from_native(cls, *a, **kw)),
    )
    batch = s.simulate_batch(s.QuarterCar(), s.StateFeedback(T.K_4_33), ROAD, 0.5, n_runs=50)
    assert len(built) == 1  # the columns' template: each run is built when asked for
    single = s.simulate(
        s.QuarterCar(),
        s.StateFeedback(T.K_4_33),
        roads.RandomRoad(256e-6, 72.0, seed=s.batch_seed(11, 37)),
        0.5,
        record_every=0,
    )
    assert batch[37].rms() == single.rms() and batch[37].peak_time() == single.peak_time()
    assert batch[37].constraints_ok() == single.constraints_ok()


def test_a_batch_of_sampled_plants_of_one_layout_is_kept_as_columns():
    plants = [s.QuarterCar(m_s=m) for m in np.linspace(900.0, 1050.0, 40)]
    batch = s.simulate_batch(plants, s.StateFeedback(T.K_4_33), ROAD, 1.0, method="exact")
    assert compact(batch)
    for i in (0, 17, 39):
        plant = plants[i]
        road = roads.RandomRoad(256e-6, 72.0, seed=s.batch_seed(11, i))
        single = s.simulate(plant, s.StateFeedback(T.K_4_33), road, 1.0, method="exact")
        assert batch[i].rms("x") == single.rms("x")
