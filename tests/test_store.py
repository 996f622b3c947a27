"""The reproduction's designs solved side by side (``experiments.store.designed_all``): the
same designs as one by one, really in other processes, errors and the design counts carried
back, one by one where no child may be made, and Ctrl-C ending the workers with the call."""

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

import suspension as s
from suspension import synthesis
from suspension import thesis as T
from suspension.errors import SynthesisError
from suspension.experiments import store


@pytest.fixture(autouse=True)
def no_design_folder(monkeypatch):
    """No folder of kept designs, whatever an earlier test in this process left."""
    monkeypatch.setattr(store, "FOLDER", None)


def process_id() -> int:
    return os.getpid()


def failing(status: str):
    raise SynthesisError("no solution here", status=status)


def test_designs_side_by_side_are_the_designs_one_by_one():
    car = s.QuarterCar()
    calls = [
        (synthesis.state_feedback, (car,), dict(u_max=1500.0)),
        (synthesis.state_feedback, (car,), dict(u_max=1000.0, stroke_limit=0.08)),
        (synthesis.analyze_state_feedback, (car, T.K_4_33), dict(u_max=1500.0)),
    ]
    together = store.designed_all(calls)
    alone = [function(*args, **kwargs) for function, args, kwargs in calls]
    for a, b in zip(together, alone, strict=True):
        assert a.gamma == b.gamma and np.array_equal(a.K, b.K) and a.verified


def test_each_call_runs_in_a_worker_process_when_this_one_may_fork():
    if store._cores() < 2:
        pytest.skip("one core: the calls run here")
    workers = store.designed_all([(process_id, (), {})] * 3)
    assert os.getpid() not in workers


def test_off_the_main_thread_the_calls_run_here_one_by_one():
    found = []
    thread = threading.Thread(
        target=lambda: found.append(store.designed_all([(process_id, (), {})] * 2))
    )
    thread.start()
    thread.join(60)
    assert found == [[os.getpid(), os.getpid()]]


def test_the_first_failing_call_raises_its_error_with_its_status():
    calls = [(process_id, (), {}), (failing, ("infeasible",), {}), (failing, ("unverified",), {})]
    with pytest.raises(SynthesisError, match="no solution here") as caught:
        store.designed_all(calls)
    assert caught.value.status == "infeasible"


def test_the_counts_and_written_files_come_back_from_the_workers(tmp_path, monkeypatch):
    monkeypatch.setattr(store, "FOLDER", tmp_path)
    monkeypatch.setattr(store, "COUNTS", dict.fromkeys(store.COUNTS, 0))
    monkeypatch.setattr(store, "_WRITTEN", set())
    car = s.QuarterCar()
    calls = [(synthesis.state_feedback, (car,), dict(u_max=u)) for u in (1500.0, 1200.0)]
    first = store.designed_all(calls)
    assert store.COUNTS == {"solved": 2, "reused": 0, "repeated": 0}
    assert len(list(tmp_path.glob("*.json"))) == 2
    again = store.designed_all(calls)  # the files this process's workers wrote
    assert store.COUNTS == {"solved": 2, "reused": 0, "repeated": 2}
    assert [d.gamma for d in again] == [d.gamma for d in first]


@pytest.mark.timed
def test_ctrl_c_ends_the_call_and_its_workers():
    script = textwrap.dedent(
        """
        import multiprocessing, signal, time
        signal.signal(signal.SIGINT, signal.default_int_handler)
        from suspension.experiments.store import designed_all
        print("started", flush=True)
        try:
            designed_all([(time.sleep, (60,), {})] * 2)
            print("finished", flush=True)
        except KeyboardInterrupt:
            print("interrupted", repr(time.time()), len(multiprocessing.active_children()),
                  flush=True)
        """
    )
    process = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    assert process.stdout.readline().strip() == "started"
    time.sleep(1.5)
    sent = time.time()
    process.send_signal(signal.SIGINT)
    out, _ = process.communicate(timeout=30)
    word, stamp, children = out.split()
    assert word == "interrupted"
    assert float(stamp) - sent < 0.5
    assert children == "0"


def test_a_valid_design_of_another_problem_under_a_calls_name_is_solved_again(
    tmp_path, monkeypatch
):
    """A design file that verifies but answers another problem (here u_max = 3000 N, and
    another car) is not taken for the call's: the call is solved again and the file replaced;
    the call's own file is reused, its integer settings read back as floats."""
    from suspension import QuarterCar
    from suspension.synthesis import load_design, state_feedback

    monkeypatch.setattr(store, "FOLDER", tmp_path)
    monkeypatch.setattr(store, "COUNTS", {"solved": 0, "reused": 0, "repeated": 0})
    args, kwargs = (QuarterCar(),), dict(u_max=1000, stroke_limit=0.1)
    path = tmp_path / store.key(state_feedback, args, kwargs)
    for other_args, other_kwargs in [
        (args, dict(u_max=3000, stroke_limit=0.1)),
        ((QuarterCar(m_s=400.0),), kwargs),
    ]:
        state_feedback(*other_args, **other_kwargs).save(path)
        design = store.designed(state_feedback, *args, **kwargs)
        assert design.settings["u_max"] == 1000 and design.plant == args[0]
        assert load_design(path).settings["u_max"] == 1000
    assert store.COUNTS == {"solved": 2, "reused": 0, "repeated": 0}
    store.designed(state_feedback, *args, **kwargs)
    assert store.COUNTS["repeated"] == 1


def test_a_design_answers_only_the_call_of_its_own_problem():
    """``poses`` refuses a design for a call of another theorem, another analysed law, or a
    keyword the design does not record (a delay bound on a delay-free design)."""
    from suspension import QuarterCar
    from suspension.synthesis import analyze_state_feedback, output_feedback, state_feedback

    car = QuarterCar()
    sf = state_feedback(car, u_max=1000, stroke_limit=0.1)
    assert store.poses(sf, state_feedback, (car,), dict(u_max=1000.0, stroke_limit=0.1))
    assert not store.poses(sf, analyze_state_feedback, (car, sf.K), dict(u_max=1000))
    analysis = analyze_state_feedback(car, T.K_4_33, u_max=1500)
    assert store.poses(analysis, analyze_state_feedback, (car, T.K_4_33), dict(u_max=1500))
    assert not store.poses(analysis, analyze_state_feedback, (car, 3 * T.K_4_33), dict(u_max=1500))
    call = dict(C=T.MEASUREMENT_3_77, u_max=1000, stroke_limit=0.1)
    of = output_feedback(car, **call)
    assert store.poses(of, output_feedback, (car,), call)
    assert not store.poses(of, output_feedback, (car,), {**call, "delay_max": 0.02})
