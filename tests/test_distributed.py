"""Batches on a real Dask LocalCluster (two worker processes): bitwise the local batch for any
task size, a failing run reported in its place, and a worker killed mid-batch changing
nothing."""

import os
import signal
import time

import numpy as np
import pytest

import suspension as s
from suspension import distributed, roads, synthesis
from suspension import thesis as T

dask_distributed = pytest.importorskip("distributed")

ROAD = roads.RandomRoad.iso("C", 25.0, seed=7)
LAW = s.StateFeedback(T.K_4_33, u_max=1500.0)


@pytest.fixture(scope="module")
def client():
    cluster = dask_distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    )
    with dask_distributed.Client(cluster) as c:
        yield c
    cluster.close()


def same(a, b):
    """Two batches hold the same runs, bitwise: seeds and every statistic."""
    return a.seeds == b.seeds and a.to_frame().equals(b.to_frame())


def test_the_tasks_cover_the_batch_once():
    assert distributed.task_bounds(10, 4) == [(0, 4), (4, 8), (8, 10)]
    assert distributed.task_bounds(3, 8) == [(0, 3)]
    per_run = {"road": list(range(10)), "plant": "shared"}
    assert distributed.task_inputs(per_run, 4, 8) == {"road": [4, 5, 6, 7], "plant": "shared"}


@pytest.mark.parametrize("task_size", [1, 7, 64])
def test_a_cluster_batch_is_bitwise_the_local_one(client, task_size):
    local = s.simulate_batch(s.QuarterCar(), LAW, ROAD, 5.0, n_runs=20)
    remote = distributed.simulate_batch(
        client, s.QuarterCar(), LAW, ROAD, 5.0, n_runs=20, task_size=task_size
    )
    assert len(remote) == 20 and same(local, remote)


def test_per_run_lists_and_faults_are_split_with_their_runs(client):
    plants = [s.QuarterCar(m_s=m) for m in np.linspace(900, 1050, 9)]
    faults = s.MarkovFaults(T.GENERATOR_4_4, T.MODES_4_35, seed=3)
    law = s.ModeFeedback(T.K_4_35, u_max=1500.0)
    local = s.simulate_batch(plants, law, ROAD, 3.0, faults=faults)
    remote = distributed.simulate_batch(client, plants, law, ROAD, 3.0, faults=faults, task_size=4)
    assert same(local, remote) and remote.fault_seeds == local.fault_seeds


def test_a_failing_run_is_reported_in_its_place(client):
    unstable = s.StateFeedback(np.array([[0.0, 0.0, 5e5, 0.0]]))
    laws = [LAW, unstable, LAW]
    out = distributed.simulate_batch(
        client, s.QuarterCar(), laws, ROAD, 2.0, errors="return", task_size=1
    )
    assert isinstance(out[1], s.SimulationError) and list(out.failed) == [1]
    with pytest.raises(s.SimulationError, match="^run 1: "):
        distributed.simulate_batch(client, s.QuarterCar(), laws, ROAD, 2.0, task_size=1)


def test_bad_settings_are_refused_before_any_task(client):
    with pytest.raises(s.SettingsError, match="^task_size"):
        distributed.simulate_batch(client, s.QuarterCar(), LAW, ROAD, 1.0, task_size=0)
    with pytest.raises(s.SettingsError, match="^errors"):
        distributed.simulate_batch(client, s.QuarterCar(), LAW, ROAD, 1.0, errors="ignore")

    empty = distributed.simulate_batch(client, s.QuarterCar(), LAW, ROAD, 1.0, n_runs=0)
    assert len(empty) == 0 and empty.to_frame().empty
    with pytest.raises(s.SettingsError, match="^record_every: 5 stores traces"):
        distributed.simulate_batch(client, s.QuarterCar(), LAW, ROAD, 1.0, record_every=5)
    with pytest.raises(s.SettingsError, match="^traces: record_every is 0"):
        distributed.simulate_batch(client, s.QuarterCar(), LAW, ROAD, 1.0, traces="somewhere")
    with pytest.raises(s.SettingsError, match="^traces: expected a directory path"):
        distributed.simulate_batch(client, s.QuarterCar(), LAW, ROAD, 1.0, traces=3, record_every=1)


def test_workers_write_the_traces_and_send_statistics(client, tmp_path):
    local = s.simulate_batch(s.QuarterCar(), LAW, ROAD, 2.0, n_runs=12, record_every=10)
    remote = distributed.simulate_batch(
        client,
        s.QuarterCar(),
        LAW,
        ROAD,
        2.0,
        n_runs=12,
        record_every=10,
        task_size=5,
        traces=tmp_path / "traces",
    )
    assert remote[0].t.size == 0  # statistics only
    assert same(local, remote)
    files = sorted((tmp_path / "traces").iterdir())
    assert [f.name for f in files] == [f"run_{i:09d}.npz" for i in range(12)]
    for i in (0, 11):
        run = s.SimulationResult.load(distributed.trace_path(tmp_path / "traces", i))
        assert np.array_equal(run.t, local[i].t) and np.array_equal(run.z1, local[i].z1)
        assert run.rms() == local[i].rms() and run.names == local[i].names


def test_a_study_run_in_parts_is_the_whole(client, tmp_path):
    whole = s.simulate_batch(s.QuarterCar(), LAW, ROAD, 2.0, n_runs=10, record_every=100)
    kw = dict(n_runs=5, task_size=2, record_every=100, traces=tmp_path)
    parts = [
        distributed.simulate_batch(client, s.QuarterCar(), LAW, ROAD, 2.0, first_run=k, **kw)
        for k in (0, 5)
    ]
    assert same(whole, s.BatchResult.concatenate(parts))
    run = s.SimulationResult.load(distributed.trace_path(tmp_path, 7))
    assert np.array_equal(run.x, whole[7].x)


def test_a_hundred_thousand_runs_keep_the_client_under_a_kilobyte_per_run(client):
    import tracemalloc

    n_runs = 100_000
    tracemalloc.start()
    try:
        batch = distributed.simulate_batch(
            client, s.QuarterCar(), LAW, ROAD, 0.005, n_runs=n_runs, task_size=10_000
        )
        held, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert len(batch) == n_runs and not batch.failed
    assert peak < 1000 * n_runs, peak  # the bound the docstring states: twice 0.4 kB a run
    assert held < 500 * n_runs, held


def test_a_worker_killed_mid_batch_changes_nothing(client):
    local = s.simulate_batch(s.QuarterCar(), LAW, ROAD, 20.0, n_runs=48)
    pids = list(client.run(os.getpid).values())
    killed = []

    def kill_a_worker_after_the_first_task(done, total):
        if done == 1:
            os.kill(pids[0], signal.SIGKILL)  # its running and finished tasks are lost
            killed.append(total)

    remote = distributed.simulate_batch(
        client,
        s.QuarterCar(),
        LAW,
        ROAD,
        20.0,
        n_runs=48,
        task_size=2,
        progress=kill_a_worker_after_the_first_task,
    )
    assert killed == [24]
    assert same(local, remote)
    # the nanny started a new worker process in its place
    deadline = time.time() + 30
    while len(client.scheduler_info()["workers"]) < 2 and time.time() < deadline:
        time.sleep(0.1)
    assert set(client.run(os.getpid).values()).isdisjoint(pids[:1])


def test_a_sweep_on_the_cluster_is_the_local_sweep(client):
    grid = {"u_max": [1.0, 1500.0, 3000.0], "stroke_limit": [1e-4, 0.08]}
    fixed = dict(plant=s.QuarterCar())
    here = distributed.sweep(None, synthesis.state_feedback, grid, **fixed)
    there = distributed.sweep(client, synthesis.state_feedback, grid, **fixed)
    assert list(there["u_max"]) == [1.0, 1.0, 1500.0, 1500.0, 3000.0, 3000.0]
    assert list(there["stroke_limit"]) == [1e-4, 0.08] * 3
    for column in ("gamma", "verified", "hinf_norm", "error"):
        assert there[column].equals(here[column]), column
    # a 0.1 mm stroke admits no design: each such point reported, and the rest solved
    assert there["error"][0].startswith("Corollary 4.2") and not there["verified"][0]
    solved = there["error"].isna()
    assert solved.tolist() == [False, True] * 3 and there["verified"][solved].all()
    for text, ref in zip(there["design"][solved], here["design"][solved]):
        a, b = synthesis.Design.from_json(text), synthesis.Design.from_json(ref)
        assert np.array_equal(a.K, b.K) and a.gamma == b.gamma and a.verified


def test_a_sweep_refuses_a_bad_grid():
    with pytest.raises(s.SettingsError, match="^grid"):
        distributed.sweep(None, synthesis.state_feedback, [1, 2])
    with pytest.raises(s.SettingsError, match=r"^grid\['u_max'\]"):
        distributed.sweep(None, synthesis.state_feedback, {"u_max": []})
