"""Ctrl-C stops every long call within a tenth of a second: each call runs in a child process,
which is sent SIGINT once the call is under way and reports when KeyboardInterrupt reached it."""

import signal
import subprocess
import sys
import textwrap
import time

import pytest

pytestmark = pytest.mark.timed  # each test times a reaction: run alone, not beside others

PRELUDE = """
import signal, sys, time
signal.signal(signal.SIGINT, signal.default_int_handler)
import numpy as np
import suspension as s
from suspension import roads, synthesis, thesis as T
"""

CALLS = {
    "a long single run": "s.simulate(s.QuarterCar(), None, roads.RandomRoad(64e-6, 20), "
    "1e5, record_every=0)",
    "a run of many substeps": "s.simulate(s.QuarterCar(), None, roads.Bump(), 1e4, "
    "substeps=10000, record_every=0)",
    "a batch in lanes": "s.simulate_batch(s.QuarterCar(), s.StateFeedback(T.K_4_33), "
    "roads.RandomRoad(64e-6, 20), 1e4, n_runs=64, method='exact')",
    "a batch of the general stepper": "s.simulate_batch(FIVE_STATES, s.StateFeedback(np.zeros("
    "(1, 5))), roads.RandomRoad(64e-6, 20), 1e4, n_runs=8, record_every=0)",
    "an LMI solve (Clarabel)": "synthesis.delay_partitioned_state_feedback(s.HalfCar(), "
    "delay_min=1e-3, delay_max=5e-3, partitions=3, solver='clarabel')",
    "a Monte Carlo of certified bounds": "synthesis.certified_bound_samples(PLANTS, T.K_4_33, "
    "u_max=1500)",
}

SETUP = {
    # a plant of no car's shape (the quarter car and a decoupled fifth state) takes the general
    # stepper: no fixed-size kernel has its dimensions
    "a batch of the general stepper": "q = s.QuarterCar().state_space(); "
    "pad = lambda m: np.hstack([m, np.zeros((m.shape[0], 1))]); "
    "FIVE_STATES = s.StateSpace(np.vstack([pad(q.A), -np.eye(5)[4:]]), "
    "np.vstack([q.B, [[0]]]), np.vstack([q.B1, [[0]]]), pad(q.C1), q.D1, pad(q.C2), q.D2)",
    "a Monte Carlo of certified bounds": "PLANTS = s.uncertainty.sampled_plants(s.QuarterCar(), "
    "{'m_s': (900, 1050)}, 20000)",
}


def child(name: str) -> str:
    call = CALLS[name]
    return PRELUDE + textwrap.dedent(
        f"""
        {SETUP.get(name, "")}
        print("started", flush=True)
        try:
            {call}
            print("finished", flush=True)
        except KeyboardInterrupt:
            print("interrupted", repr(time.time()), flush=True)
        """
    )


def assert_stopped_within_a_tenth_of_a_second(name: str, code: str) -> None:
    """Runs ``code`` in a child process, sends it SIGINT once it printed "started" and the
    call is well under way, and asserts the call was interrupted within 0.1 s."""
    process = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert process.stdout.readline().strip() == "started"
    time.sleep(1.5)  # well into the call
    sent = time.time()
    process.send_signal(signal.SIGINT)
    out, _ = process.communicate(timeout=60)
    word, *stamp = out.split()
    assert word == "interrupted", f"{name}: {out!r}"
    assert float(stamp[0]) - sent < 0.1, f"{name}: {float(stamp[0]) - sent:.3f} s"


@pytest.mark.parametrize("name", list(CALLS))
def test_ctrl_c_stops_a_long_call_within_a_tenth_of_a_second(name):
    assert_stopped_within_a_tenth_of_a_second(name, child(name))


def _solve_state_feedback(queue=None):
    import suspension as s
    from suspension import synthesis

    gamma = synthesis.state_feedback(s.QuarterCar(), u_max=1500.0).gamma
    if queue is None:
        return gamma
    queue.put(gamma)


def test_solves_off_the_main_thread_and_in_daemonic_workers_run_in_place():
    """A Dask or multiprocessing worker is daemonic (it may not fork a solver), a thread gets
    no signals: there the solve runs in place, with the same result."""
    import multiprocessing
    import threading

    here = _solve_state_feedback()
    found = []
    thread = threading.Thread(target=lambda: found.append(_solve_state_feedback()))
    thread.start()
    thread.join(120)
    context = multiprocessing.get_context("spawn")
    queue = context.Queue()
    worker = context.Process(target=_solve_state_feedback, args=(queue,), daemon=True)
    worker.start()
    found.append(queue.get(timeout=60))
    worker.join(60)
    assert found == [here, here]


THREADED = {
    "a batch in lanes": CALLS["a batch in lanes"],
    "a batch of the general stepper": CALLS["a batch of the general stepper"],
    "a long single run": CALLS["a long single run"],
}


def threaded_child(name: str) -> str:
    """The call in a worker thread; the main thread waits for KeyboardInterrupt."""
    return PRELUDE + textwrap.dedent(
        f"""
        import threading
        {SETUP.get(name, "")}
        outcome = []
        def work():
            try:
                {THREADED[name]}
                outcome.append(("finished", time.time()))
            except KeyboardInterrupt:
                outcome.append(("interrupted", time.time()))
        worker = threading.Thread(target=work)
        worker.start()
        print("started", flush=True)
        try:
            while worker.is_alive():
                time.sleep(0.01)
        except KeyboardInterrupt:
            worker.join(60)
        word, when = outcome[0]
        print(word, repr(when), flush=True)
        """
    )


@pytest.mark.parametrize("name", list(THREADED))
def test_ctrl_c_stops_a_long_call_in_a_worker_thread_within_a_tenth_of_a_second(name):
    assert_stopped_within_a_tenth_of_a_second(name, threaded_child(name))


def test_a_handler_of_the_program_still_runs_and_later_calls_are_not_interrupted():
    """The library chains its handler before the program's; a call begun after an interrupt
    runs to its end."""
    code = textwrap.dedent(
        """
        import signal, threading
        seen = []
        signal.signal(signal.SIGINT, lambda signum, frame: seen.append(signum))
        import suspension as s
        from suspension import roads
        signal.raise_signal(signal.SIGINT)
        res = s.simulate(s.QuarterCar(), None, roads.Bump(), 1.0)
        thread = threading.Thread(target=s.interrupt)
        thread.start(); thread.join()
        res = s.simulate(s.QuarterCar(), None, roads.Bump(), 1.0)
        print(seen == [signal.SIGINT], res.duration)
        """
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["True", "1.0"], out


def _run_child(code: str, timeout: float = 120) -> list[str]:
    out = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=timeout,
        check=True,
    )
    return out.stdout.split()


def test_an_interrupt_during_a_batchs_preparation_stops_it():
    """The call begins when it is entered: an interrupt while Python still builds the runs'
    specs stops the batch at its first look."""
    words = _run_child(
        """
        import threading, time
        import suspension as s
        from suspension import roads, thesis as T
        outcome = []
        def work():
            try:
                s.simulate_batch(s.QuarterCar(), s.StateFeedback(T.K_4_33),
                                 roads.RandomRoad(64e-6, 20), 200.0, n_runs=20000)
                outcome.append("finished")
            except KeyboardInterrupt:
                outcome.append("interrupted")
        worker = threading.Thread(target=work)
        worker.start()
        time.sleep(0.05)  # the batch is still building its 20000 specs
        s.interrupt()
        worker.join(120)
        print(outcome[0])
        """
    )
    assert words == ["interrupted"]


def test_a_library_imported_first_in_a_worker_thread_still_hears_ctrl_c():
    words = _run_child(
        """
        import signal, threading, time
        def load():
            import suspension
        loader = threading.Thread(target=load)
        loader.start(); loader.join()
        time.sleep(0.05)  # the main thread runs Python: the pending installation runs
        print(getattr(signal.getsignal(signal.SIGINT), "chained_by_suspension", False))
        """
    )
    assert words == ["True"]


def test_a_monte_carlo_of_certified_bounds_in_a_worker_thread_stops_on_an_interrupt():
    words = _run_child(
        """
        import threading, time
        import suspension as s
        from suspension import synthesis, thesis as T
        plants = s.uncertainty.sampled_plants(s.QuarterCar(), {"m_s": (900, 1050)}, 20000)
        outcome = []
        def work():
            try:
                synthesis.certified_bound_samples(plants, T.K_4_33, u_max=1500)
                outcome.append("finished")
            except KeyboardInterrupt:
                outcome.append(("interrupted", time.time()))
        worker = threading.Thread(target=work)
        worker.start()
        time.sleep(1.0)
        sent = time.time()
        s.interrupt()
        worker.join(120)
        word, when = outcome[0]
        print(word, when - sent < 1.0)
        """
    )
    assert words == ["interrupted", "True"]
