"""Benchmark: steps per second of the native simulator (RK4 and exact discretisation) beside
lean numba loops (when installed: ``pip install suspension[bench]``), a numpy fixed-step loop
and ``scipy.integrate.solve_ivp``, on the same random-road run, as ratios measured in one run.

    python -m suspension.bench                 # 100 s at 1 kHz, quarter, half and full car
    python -m suspension.bench --duration 20 --models quarter
    python -m suspension.bench --duration 20 --markdown   # the tables of docs/performance.md

The run: white-noise ground velocity (thesis grade C at 25 km/h), state feedback u = K x with a
zero gain (the law is evaluated, the loop stays passive), and for the native simulator, numba
and the numpy loop the time-varying actuator delay 1 + 4|sin t| ms read by linear
interpolation. The numba contenders (:mod:`suspension._bench_numba`) compute what
``simulate(..., record_every=0)`` returns, the statistics of every channel, and nothing more
(a test holds their statistics to the native run's); they run the native RK4, the native
exact step (first-order hold of the force) and a cheaper zero-order hold, each compiled with
IEEE arithmetic and with fastmath ("fm"). Then the same with every step's sample stored.
``solve_ivp`` (RK45, rtol 1e-6, max_step = dt) cannot express the delay and runs without it;
the native simulator also runs without it ("no delay" columns). Then: each controller law's
cost, the exact step's cost as its inputs get cheaper (the delay as a table, constant, a flat
road), and batches run by run and in lanes on 1 and 2 threads. Single runs are timed in the
CPU time of the thread that runs them (the process's CPU time also counted BLAS worker threads
spinning after the contender's setup, up to a second core: it had halved numba's rates at
random), batches in wall time, each the best of ``--rounds`` (:data:`ROUNDS`) rounds that
alternate the contenders (the numpy loop and solve_ivp once): a shared machine's speed drifts
by up to 2 x within seconds, and many short alternating rounds time every contender in its
fast phases.
"""

from __future__ import annotations

import argparse
import datetime
import functools
import math
import os
import platform
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from . import delays, roads
from ._version import __version__
from .controllers import StateFeedback
from .models import FullCar, HalfCar, QuarterCar
from .sim import simulate, simulate_batch

MODELS = {"quarter": QuarterCar, "half": HalfCar, "full": FullCar}
DT = 1e-3
DELAY = delays.Sinusoidal(1e-3, 4e-3, 1, absolute=True)
"""The bench's time-varying actuator delay, 1 + 4|sin t| ms (``_delay_s`` for the numpy loop)."""
ROUNDS = 7
"""Alternating rounds per timing by default (each rate is the best of them)."""


def _road(model):
    return roads.RandomRoad(64e-6, 25, seed=1, independent_tracks=isinstance(model, FullCar))


def _delay_s(t):
    return 1e-3 + 4e-3 * abs(math.sin(t))


def native(model, duration, method="rk4", delay=True, record_every=0):
    """CPU seconds of ``simulate`` on the bench's run (its law, road and delay made outside
    the timing, as the numba contenders' arguments are)."""
    n_u, n_x = len(model.input_names), len(model.state_names)
    law, road = StateFeedback(np.zeros((n_u, n_x))), _road(model)
    delay = DELAY if delay else None
    start = time.thread_time()
    simulate(model, law, road, duration, DT, delay, record_every=record_every, method=method)
    return time.thread_time() - start


def _hold_matrices(ss, h):
    """Phi, Gamma0, Gamma1 (first-order hold of the force) and Psi0 (held road), as in the
    core's exact step, from scipy's expm of the augmented generator."""
    from scipy.linalg import expm

    n, nu, nw = ss.A.shape[0], ss.B.shape[1], ss.B1.shape[1]
    m = np.zeros((n + 2 * nu + nw, n + 2 * nu + nw))
    m[:n, :n], m[:n, n : n + nu], m[:n, n + 2 * nu :] = ss.A, ss.B, ss.B1
    m[n : n + nu, n + nu : n + 2 * nu] = np.eye(nu)
    e = expm(m * h)
    g0, g1 = e[:n, n : n + nu], e[:n, n + nu : n + 2 * nu] / h
    return e[:n, :n], g0, g1, e[:n, n + 2 * nu :]


def _numba():
    """:mod:`suspension._bench_numba`, None when numba is not installed."""
    try:
        from . import _bench_numba
    except ImportError:
        return None
    return _bench_numba


def numba_arguments(model, method: str, gain=None, sigma=None, x0=None) -> tuple:
    """The leading arguments of a numba contender for ``model``'s run (a zero gain, the
    bench's road, a zero initial state unless given): method 'rk4', 'exact' or 'zoh'."""
    ss = model.state_space()
    n, nu = ss.A.shape[0], ss.B.shape[1]
    K = np.zeros((nu, n)) if gain is None else np.asarray(gain, float)
    sigma = math.sqrt(_road(model).velocity_psd() / (2 * DT)) if sigma is None else sigma
    x0 = np.zeros(n) if x0 is None else np.asarray(x0, float)
    out = tuple(np.ascontiguousarray(m) for m in (ss.C1, ss.D1, ss.C2, ss.D2))
    if method == "rk4":
        return (ss.A, ss.B, ss.B1, K, out, sigma, x0)
    phi, g0, g1, psi0 = (np.ascontiguousarray(m) for m in _hold_matrices(ss, DT))
    return (phi, g0, g1 if method == "exact" else None, psi0, K, out, sigma, x0)


def numba_run(model, duration, method: str, flags: str = "ieee", record: bool = False):
    """CPU seconds of the numba contender (compiled outside the timing); nan without numba."""
    module = _numba()
    if module is None:
        return math.nan
    kernel = (module.rk4 if method == "rk4" else module.exact)[flags]
    args = numba_arguments(model, method)
    n_steps, width = round(duration / DT), _channels(model)
    kernel(*args, 10, DT, 1, np.empty((11, width)) if record else None)
    start = time.thread_time()
    kernel(*args, n_steps, DT, 1, np.empty((n_steps + 1, width)) if record else None)
    return time.thread_time() - start


def _channels(model) -> int:
    """The sample's width: x, z1, z2, u, u_applied, w."""
    ss = model.state_space()
    return ss.A.shape[0] + ss.C1.shape[0] + ss.C2.shape[0] + 2 * ss.B.shape[1] + ss.B1.shape[1]


def _road_samples(model, n_steps, rng):
    """Ground input per step: velocity (quarter, half) or displacement (full car)."""
    sigma = math.sqrt(_road(model).velocity_psd() / (2 * DT))
    lag = [round(offset / (25 / 3.6) / DT) for _, offset in model.wheels]
    v = sigma * rng.standard_normal((n_steps + max(lag) + 1, 2))
    track = [0 if "right" not in name else 1 for name, _ in model.wheels]
    w = np.stack([np.roll(v[:, tr], lg)[: n_steps + 1] for tr, lg in zip(track, lag)], axis=1)
    if model.disturbance == "road_displacement":
        w = np.cumsum(w, axis=0) * DT
    return w


def numpy_loop(model, duration):
    """The same fixed-step RK4 with the delayed force, as a plain numpy loop."""
    ss = model.state_space()
    a, b, b1 = ss.A, ss.B, ss.B1
    n_steps = round(duration / DT)
    K = np.zeros((b.shape[1], a.shape[0]))
    w = _road_samples(model, n_steps, np.random.default_rng(1))
    start = time.thread_time()
    x = np.zeros(a.shape[0])
    u_hist = np.zeros((n_steps + 1, b.shape[1]))

    def applied(t, u_stage, k):
        tau = t - _delay_s(t)
        if tau < 0:
            return np.zeros_like(u_stage)
        j = int(tau / DT)
        if j >= k:
            span = t - k * DT
            frac = 0.0 if span <= 0 else min((tau - k * DT) / span, 1.0)
            return u_hist[k] + frac * (u_stage - u_hist[k])
        frac = tau / DT - j
        return u_hist[j] + frac * (u_hist[j + 1] - u_hist[j])

    def f(t, x, wk, k):
        u = K @ x
        return a @ x + b @ applied(t, u, k) + b1 @ wk, u

    for k in range(n_steps):
        t = k * DT
        k1, u = f(t, x, w[k], k)
        u_hist[k] = u
        k2, _ = f(t + DT / 2, x + DT / 2 * k1, w[k], k)
        k3, _ = f(t + DT / 2, x + DT / 2 * k2, w[k], k)
        k4, _ = f(t + DT, x + DT * k3, w[k], k)
        x = x + DT / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return time.thread_time() - start


def scipy_ivp(model, duration):
    """solve_ivp (RK45) on the delay-free loop with the piecewise-constant road."""
    from scipy.integrate import solve_ivp

    ss = model.state_space()
    a, b1 = ss.A, ss.B1
    n_steps = round(duration / DT)
    w = _road_samples(model, n_steps, np.random.default_rng(1))
    start = time.thread_time()
    solve_ivp(
        lambda t, x: a @ x + b1 @ w[min(int(t / DT), n_steps)],
        (0.0, duration),
        np.zeros(a.shape[0]),
        method="RK45",
        rtol=1e-6,
        atol=1e-9,
        max_step=DT,
        t_eval=np.arange(n_steps + 1) * DT,
    )
    return time.thread_time() - start


def _law_cases() -> list[tuple]:
    """(model name, law, model, controller, extra settings) of each controller law timed:
    the quarter car under the thesis's laws, the half car under state feedback and the
    adaptive sliding mode."""
    from . import thesis as T
    from .controllers import (
        FuzzyStateFeedback,
        ModeFeedback,
        OutputFeedback,
        SlidingMode,
    )
    from .faults import MarkovFaults
    from .models import SinusoidalMass

    quarter, half = QuarterCar(), HalfCar(m_s=700, m_uf=40.4, m_ur=45)
    varying = QuarterCar(m_s=SinusoidalMass(973, 100), m_u=SinusoidalMass.cosine(114, 10))
    ss = quarter.state_space()
    c = np.array([[1.0, 1.0, 1.0, 0.0]])
    observer = OutputFeedback(
        ss.A + ss.B @ T.K_4_33 - 0.01 * np.eye(4), 0.01 * np.eye(4), np.zeros((4, 1)), T.K_4_33, c
    )
    cases = [
        ("quarter", "state feedback", quarter, StateFeedback(T.K_4_33), {}),
        (
            "quarter",
            "mode feedback + Markov faults",
            quarter,
            ModeFeedback(T.K_4_35),
            {"faults": MarkovFaults(T.GENERATOR_4_4, T.MODES_4_35, effectiveness="uniform")},
        ),
        ("quarter", "state feedback, varying masses", varying, StateFeedback(T.K_4_33), {}),
        (
            "quarter",
            "fuzzy PDC, varying masses",
            varying,
            FuzzyStateFeedback(T.K_5_29, T.RANGES_5_5),
            {},
        ),
        ("quarter", "dynamic output feedback", quarter, observer, {}),
        ("half", "state feedback", half, StateFeedback(T.K_6_4[0]), {}),
        (
            "half",
            "adaptive sliding mode",
            half,
            SlidingMode(T.K_6_4, T.RANGES_6_4, -T.SURFACE_6_18),
            {"actuator_nonlinearity": T.NONLINEARITY_6_4},
        ),
    ]
    return cases


def _fastest(timers: list, rounds: int) -> list[float]:
    """The least of ``rounds`` alternating calls of each timer (a function returning
    seconds), so that the machine's drift hits all alike."""
    best = [math.inf] * len(timers)
    for _ in range(rounds):
        for i, timer in enumerate(timers):
            best[i] = min(best[i], timer())
    return best


def _costs(cases: list, seconds: list[float], per: float) -> list[tuple[str, float, float]]:
    """(case name, seconds / per, cost against the first case of the same model) rows."""
    rows, base = [], {}
    for (model_name, law, *_), s in zip(cases, seconds):
        base.setdefault(model_name, s)
        rows.append((f"{model_name}: {law}", s / per, s / base[model_name]))
    return rows


def _law_delay(model_name: str):
    """The quarter car's runs have the delay 1 + 4|sin t| ms; the half car's none, as
    Chapter 6 has none."""
    return DELAY if model_name == "quarter" else None


def _law_timer(case: tuple, duration: float, batch_runs: int | None = None):
    """A function timing one run of the law case (CPU seconds of its thread), or with
    ``batch_runs`` one batch of that many runs on one thread (wall seconds)."""
    model_name, _, model, ctrl, extra = case
    run = dict(dt=DT, delay=_law_delay(model_name), stroke_limit=0.1) | extra
    if batch_runs is None:
        call, clock, run["record_every"] = simulate, time.thread_time, 0
    else:
        call, clock = simulate_batch, time.perf_counter
        run |= dict(n_runs=batch_runs, threads=1)
    call(model, ctrl, _road(model), 0.1, **run)  # warm-up: first-call costs stay out

    def seconds():
        start = clock()
        call(model, ctrl, _road(model), duration, **run)
        return clock() - start

    return seconds


def law_costs(duration: float, rounds: int = ROUNDS) -> list[tuple[str, float, float]]:
    """Native steps/s of each controller law on the same random-road run, and its cost
    relative to plain state feedback on the same model (quarter car with the delay
    1 + 4|sin t| ms; half car without), each the best of ``rounds`` alternating rounds."""
    cases = _law_cases()
    timers = [_law_timer(case, duration) for case in cases]
    rows = _costs(cases, _fastest(timers, rounds), 1.0)
    steps = round(duration / DT)
    return [(name, steps / seconds, cost) for name, seconds, cost in rows]


def lane_law_costs(
    duration: float, runs: int = 16, rounds: int = ROUNDS
) -> list[tuple[str, float, float]]:
    """Nanoseconds per run and step of each controller law in a lane batch (``runs`` runs
    differing by road seed, one thread, wall time), and the cost relative to the same
    model's constant-mass state feedback, each the best of ``rounds`` alternating rounds."""
    cases = _law_cases()
    timers = [_law_timer(case, duration, runs) for case in cases]
    return _costs(cases, _fastest(timers, rounds), runs * round(duration / DT) * 1e-9)


def input_costs(duration: float, repeats: int = 5) -> list[tuple[str, float, float]]:
    """Native exact-discretisation steps/s of the quarter car under the thesis's gain (4.33)
    as the inputs get cheaper: the delay profile's sine evaluated in the loop, the same delay
    given as samples at every step (``delays.Sampled``, a table read in O(1)), a constant
    delay, and a flat road with the constant delay (the step and its statistics alone). Best
    of ``repeats`` alternating rounds. The third value is the relative change of the RMS body
    acceleration against the first row, for the tabulated delay (nan for the others, whose
    inputs differ)."""
    from . import thesis as T

    model = QuarterCar()
    t = np.arange(round(duration / DT) + 1) * DT
    table = delays.Sampled(None, 1e-3 + 4e-3 * np.abs(np.sin(t)))
    cases = [
        ("random road, delay 1 + 4|sin t| ms", _road(model), DELAY),
        ("random road, the same delay as samples", _road(model), table),
        ("random road, constant delay 3 ms", _road(model), 3e-3),
        ("flat road, constant delay 3 ms", roads.Flat(), 3e-3),
    ]
    gain = StateFeedback(T.K_4_33)
    best = [math.inf] * len(cases)
    rms = [0.0] * len(cases)
    for _ in range(repeats):
        for i, (_, road, delay) in enumerate(cases):
            start = time.thread_time()
            out = simulate(model, gain, road, duration, DT, delay, record_every=0, method="exact")
            best[i] = min(best[i], time.thread_time() - start)
            rms[i] = out.rms()["body_acceleration"]
    steps = round(duration / DT)
    change = [math.nan, (rms[1] - rms[0]) / rms[0], math.nan, math.nan]
    return [(name, steps / b, c) for (name, _, _), b, c in zip(cases, best, change)]


def batch_rate(
    threads: int,
    runs: int,
    duration: float,
    model=None,
    method: str = "rk4",
    lanes: bool = True,
) -> float:
    """Runs per second (wall time) of a batch of runs differing by road seed."""
    model = model or QuarterCar()
    shape = (len(model.input_names), len(model.state_names))
    start = time.perf_counter()
    simulate_batch(
        model,
        StateFeedback(np.zeros(shape)),
        _road(model),
        duration,
        DT,
        DELAY,
        n_runs=runs,
        threads=threads,
        method=method,
        lanes=lanes,
    )
    return runs / (time.perf_counter() - start)


def lane_rates(
    model,
    runs: int,
    duration: float,
    method: str = "exact",
    repeats: int = ROUNDS,
    alongside: dict | None = None,
) -> dict[str, float]:
    """Batch rates, run by run and in lanes, 1 and 2 threads: the best of `repeats` rounds
    that alternate the four, so that the machine's drift hits all alike. ``alongside``:
    single-run contenders (name -> function(model, duration) -> CPU seconds, as
    `CONTENDERS`) timed in the same rounds, their best in steps/s under their names."""
    alongside = alongside or {}
    keys = [(t, lanes) for t in (1, 2) for lanes in (False, True)]
    best = dict.fromkeys(keys, 0.0)
    fastest = dict.fromkeys(alongside, math.inf)
    batch_rate(1, 2, 1.0, model, method)  # warm-up
    for _ in range(repeats):
        for threads, lanes in keys:
            rate = batch_rate(threads, runs, duration, model, method, lanes)
            best[threads, lanes] = max(best[threads, lanes], rate)
        for name, contender in alongside.items():
            seconds = contender(model, duration)  # nan without numba: stays nan
            fastest[name] = seconds if math.isnan(seconds) else min(fastest[name], seconds)
    rates = {
        f"{t} thread{'s' * (t > 1)}, {'lanes' if in_lanes else 'runs'}": r
        for (t, in_lanes), r in best.items()
    }
    steps = round(duration / DT)
    return rates | {name: steps / seconds for name, seconds in fastest.items()}


OVERHEAD_RUNS = (2000, 0.5, 16, 62.5)
"""The per-run overhead's batches: 2000 runs of 0.5 s against 16 runs of 62.5 s, the same
steps in all."""


def per_run_overhead(method: str, rounds: int = ROUNDS, batches=OVERHEAD_RUNS) -> tuple:
    """What a batch costs a run beyond its stepping: the CPU seconds (process time, one
    thread, statistics only, best of ``rounds`` alternating rounds) of many short runs and of
    few long ones of the same total steps (quarter car, state feedback (4.33), a random road
    whose seed differs by run), and their difference per short run in us.

    Parameters
    ----------
    method : {'rk4', 'exact'}
        The step.
    rounds : int
        Alternating rounds; each time is the best.
    batches : (int, float, int, float)
        Short runs, their duration (s), long runs, theirs (s): :data:`OVERHEAD_RUNS`.

    Returns
    -------
    tuple of float
        (short batch s, long batch s, us a short run above its stepping).
    """
    from . import thesis as T

    car, law = QuarterCar(), StateFeedback(T.K_4_33)
    road = roads.RandomRoad(64e-6, 72.0)
    n_short, short, n_long, long = batches

    def timer(n_runs: int, duration: float):
        def seconds() -> float:
            start = time.process_time()
            simulate_batch(car, law, road, duration, n_runs=n_runs, threads=1, method=method)
            return time.process_time() - start

        return seconds

    timer(8, 0.1)()  # warm-up
    best_short, best_long = _fastest([timer(n_short, short), timer(n_long, long)], rounds)
    return best_short, best_long, (best_short - best_long) / n_short * 1e6


def main(argv=None) -> int:
    """The benchmark's command line: every table, printed as text or as Markdown.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (``sys.argv[1:]`` when None).

    Returns
    -------
    int
        The exit status.
    """
    p = argparse.ArgumentParser(prog="python -m suspension.bench", description=__doc__)
    p.add_argument("--duration", type=float, default=100.0, help="simulated time, s")
    p.add_argument("--models", nargs="+", choices=list(MODELS), default=list(MODELS))
    p.add_argument("--batch-runs", type=int, default=32)
    p.add_argument(
        "--rounds", type=int, default=ROUNDS, help="alternating rounds; each rate is the best"
    )
    p.add_argument(
        "--markdown",
        action="store_true",
        help="print the tables as Markdown, under a line naming the machine, its vector "
        "width, the date and the commit",
    )
    args = p.parse_args(argv)
    if args.rounds < 1:
        p.error(f"--rounds: expected a positive integer, got {args.rounds}")
    render = markdown if args.markdown else text
    command = " ".join(["python -m suspension.bench", *(sys.argv[1:] if argv is None else argv)])
    print(machine_line(command, args.markdown) + "\n")
    print(
        f"The run: {args.duration:g} s at {1 / DT:g} Hz ({round(args.duration / DT)} steps), "
        "random road, state feedback, delay 1 + 4|sin t| ms (solve_ivp without delay).\n"
    )
    if _numba() is None:
        print("numba is not installed: its columns are nan (pip install numba)\n")
    for table in _tables(args):
        print(render(table) + "\n", flush=True)
    return 0


def _tables(args) -> Iterator[Table]:
    """Every table of the benchmark, each yielded as soon as it is measured."""
    yield from _contender_tables(args.models, args.duration, args.rounds)
    rows = [
        (name, _g(rate), f"{cost:.2f}")
        for name, rate, cost in law_costs(args.duration, args.rounds)
    ]
    yield Table(
        f"controller laws, single runs (native, best of {args.rounds} rounds)",
        ("law", "steps/s", "cost vs K x"),
        tuple(rows),
    )
    runs = 16
    costs = lane_law_costs(min(args.duration, 20.0), runs, args.rounds)
    yield Table(
        f"controller laws in lanes ({runs} runs, 1 thread, best of {args.rounds} rounds)",
        ("law", "ns/run-step", "cost vs K x"),
        tuple((name, f"{ns:.1f}", f"{cost:.2f}") for name, ns, cost in costs),
    )
    yield Table(
        "quarter car, exact step, as its inputs get cheaper (best of 5 rounds; rms change: "
        "the tabulated delay against the sine)",
        ("inputs", "steps/s", "rms change"),
        tuple((name, _g(rate), f"{c:.1e}") for name, rate, c in input_costs(args.duration)),
    )
    yield from _batch_tables(args.models, args.batch_runs, min(args.duration, 20.0), args.rounds)
    yield _overhead_table(args.rounds)


def _overhead_table(rounds: int) -> Table:
    """The per-run overhead of short runs (:func:`per_run_overhead`) for both steps."""
    n_short, short, n_long, long = OVERHEAD_RUNS
    rows = []
    for method in ("rk4", "exact"):
        s, lng, us = per_run_overhead(method, rounds)
        rows.append((f"quarter {method}", f"{s:.3f}", f"{lng:.3f}", f"{s / lng:.2f}", f"{us:.1f}"))
    return Table(
        f"per-run overhead: {n_short} runs of {short:g} s against {n_long} runs of {long:g} s "
        f"(the same steps), 1 thread, CPU time, best of {rounds} rounds",
        ("batch", "short runs, s", "long runs, s", "ratio", "us a run above the stepping"),
        tuple(rows),
    )


CONTENDERS = {
    "native rk4": native,
    "native exact": functools.partial(native, method="exact"),
    "rk4, no delay": functools.partial(native, delay=False),
    "exact, no delay": functools.partial(native, method="exact", delay=False),
    "numba rk4": functools.partial(numba_run, method="rk4"),
    "numba exact": functools.partial(numba_run, method="exact"),
    "numba zoh": functools.partial(numba_run, method="zoh"),
    "numba rk4 fm": functools.partial(numba_run, method="rk4", flags="fastmath"),
    "numba zoh fm": functools.partial(numba_run, method="zoh", flags="fastmath"),
    "numpy rk4": numpy_loop,
    "solve_ivp": scipy_ivp,
}
"""The single-run contenders, recording off: column name -> function(model, duration) ->
CPU seconds. "fm": numba's fastmath."""

RECORDING = {
    "native rk4": functools.partial(native, record_every=1),
    "native exact": functools.partial(native, method="exact", record_every=1),
    "numba rk4": functools.partial(numba_run, method="rk4", record=True),
    "numba exact": functools.partial(numba_run, method="exact", record=True),
    "numba zoh": functools.partial(numba_run, method="zoh", record=True),
    "numba rk4 fm": functools.partial(numba_run, method="rk4", flags="fastmath", record=True),
    "numba zoh fm": functools.partial(numba_run, method="zoh", flags="fastmath", record=True),
}
"""The single-run contenders with every step's sample stored."""

RATIOS = {
    "rk4/numba": ("native rk4", "numba rk4"),
    "rk4/fm": ("native rk4", "numba rk4 fm"),
    "exact/numba": ("native exact", "numba exact"),
    "exact/zoh": ("native exact", "numba zoh"),
    "exact/zoh fm": ("native exact", "numba zoh fm"),
}
"""The native-against-numba ratios printed with recording off and on."""


ONCE = ("numpy rk4", "solve_ivp")
"""Contenders timed in the first round only (seconds, not milliseconds, a run)."""


def _rates(contenders, model, steps: int, duration: float, rounds: int = ROUNDS) -> dict:
    """Steps/s of each contender: the best of ``rounds`` rounds that alternate them (so the
    machine's drift hits all alike)."""
    best = {c: f(model, duration) for c, f in contenders.items()}
    for _ in range(rounds - 1):
        for c, f in contenders.items():
            if c not in ONCE:
                best[c] = min(best[c], f(model, duration))  # nan (no numba) stays nan
    return {c: steps / seconds for c, seconds in best.items()}


@dataclass(frozen=True)
class Table:
    """One table of the benchmark: a title, the column names (the first names the rows) and
    the rows of formatted cells."""

    title: str
    columns: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]


def text(table: Table) -> str:
    """``table`` as aligned plain text under its title.

    Parameters
    ----------
    table : Table
        The table.

    Returns
    -------
    str
        The title line, then the header and one line per row (the first column left-aligned,
        the others right-aligned).
    """
    lines = [table.columns, *table.rows]
    widths = [max(len(line[i]) for line in lines) for i in range(len(table.columns))]
    body = [
        line[0].ljust(widths[0]) + "".join(c.rjust(w + 2) for c, w in zip(line[1:], widths[1:]))
        for line in lines
    ]
    return "\n".join([table.title, *body])


def markdown(table: Table) -> str:
    """``table`` as a Markdown table under its title in bold.

    Parameters
    ----------
    table : Table
        The table.

    Returns
    -------
    str
        The title, a blank line, the header, the rule (numbers right-aligned) and the rows;
        a ``|`` inside a cell is escaped.
    """

    def line(cells) -> str:
        return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"

    rule = "|" + "|".join(["---", *["---:"] * (len(table.columns) - 1)]) + "|"
    return "\n".join([f"**{table.title}**", "", line(table.columns), rule, *map(line, table.rows)])


def _g(x: float) -> str:
    """``x`` to three significant digits, an exponent written as in 3.4e6."""
    mantissa, e, exponent = f"{x:.3g}".partition("e")
    return f"{mantissa}e{int(exponent)}" if e else mantissa


def _cpuinfo() -> dict[str, str]:
    """The first processor's fields of ``/proc/cpuinfo`` (empty where there is none)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            block = f.read().split("\n\n", 1)[0]
    except OSError:
        return {}
    return {k.strip(): v.strip() for k, _, v in (x.partition(":") for x in block.splitlines())}


def vector_width() -> str:
    """The instruction set the lane kernels run on this processor.

    The core picks at run time the widest of AVX-512F (eight doubles a register), AVX2 (four)
    and its portable copy; this reads the same flags from ``/proc/cpuinfo``.

    Returns
    -------
    str
        'AVX-512', 'AVX2', 'portable' (a processor without them) or 'unknown' (an x86
        machine whose flags cannot be read here).
    """
    flags = _cpuinfo().get("flags")
    if flags is None:
        x86 = platform.machine().lower() in ("x86_64", "amd64")
        return "unknown" if x86 else "portable"
    flags = set(flags.split())
    return "AVX-512" if "avx512f" in flags else "AVX2" if "avx2" in flags else "portable"


def _commit() -> str:
    """The short commit of the checkout the package runs from, '+' marking local changes;
    the package version where it is not a git checkout."""
    here = os.path.dirname(os.path.abspath(__file__))
    try:
        git = functools.partial(
            subprocess.run, cwd=here, capture_output=True, text=True, check=True, timeout=10
        )
        commit = git(["git", "rev-parse", "--short", "HEAD"]).stdout.strip()
        changed = git(["git", "status", "--porcelain", "--untracked-files=no"]).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return f"suspension {__version__} (not a git checkout)"
    return f"{commit}{'+' if changed else ''} (suspension {__version__})"


def machine_line(command: str, markdown: bool = False) -> str:
    """The line the tables stand under: the command, date, commit, processor, vector width,
    cores, load and the versions that matter.

    Parameters
    ----------
    command : str
        The command line that measures the tables.
    markdown : bool, optional
        Write the command as code (Markdown).

    Returns
    -------
    str
        One line.
    """
    info = _cpuinfo()
    cpu = info.get("model name") or platform.processor() or platform.machine()
    load = f", load average {os.getloadavg()[0]:.1f}" if hasattr(os, "getloadavg") else ""
    numba = _numba()
    versions = f"Python {platform.python_version()}, numpy {np.__version__}"
    if numba is not None:
        import numba as nb

        versions += f", numba {nb.__version__}"
    quoted = f"`{command}`" if markdown else command
    return (
        f"Measured by {quoted} on {datetime.date.today().isoformat()} at commit {_commit()}: "
        f"{cpu}, vector width {vector_width()}, {os.cpu_count()} cores{load}; {versions}."
    )


def _rates(contenders, model, steps: int, duration: float, rounds: int = ROUNDS) -> dict:
    """Steps/s of each contender: the best of ``rounds`` rounds that alternate them (so the
    machine's drift hits all alike)."""
    best = {c: f(model, duration) for c, f in contenders.items()}
    for _ in range(rounds - 1):
        for c, f in contenders.items():
            if c not in ONCE:
                best[c] = min(best[c], f(model, duration))  # nan (no numba) stays nan
    return {c: steps / seconds for c, seconds in best.items()}


def _contender_tables(models, duration: float, rounds: int = ROUNDS) -> Iterator[Table]:
    """Steps per second of every contender on each model, recording off and on, then the
    native ratios."""
    steps = round(duration / DT)
    tables = {"recording off": CONTENDERS, "recording on (every step)": RECORDING}
    rates = {title: {} for title in tables}
    for title, contenders in tables.items():
        rows = []
        for name in models:
            model = MODELS[name]()
            native(model, 1.0)  # warm-up: first-call costs stay out of the timing
            rates[title][name] = _rates(contenders, model, steps, duration, rounds)
            rows.append((name, *map(_g, rates[title][name].values())))
        yield Table(
            f"single runs, {title}, steps/s (best of {rounds} rounds; numpy and solve_ivp once)",
            ("model", *contenders),
            tuple(rows),
        )
    rows = [
        (f"{name}, {title.split(' (')[0]}", *(f"{r[a] / r[b]:.2f}" for a, b in RATIOS.values()))
        for title, by_model in rates.items()
        for name, r in by_model.items()
    ]
    yield Table("native / numba, the tables above", ("model", *RATIOS), tuple(rows))
    rows = [
        (
            name,
            f"{r['native rk4'] / r['numpy rk4']:.1f}",
            f"{r['native rk4'] / r['solve_ivp']:.0f}",
            f"{r['native exact'] / r['native rk4']:.2f}",
        )
        for name, r in rates["recording off"].items()
    ]
    yield Table(
        "native against the numpy loop and solve_ivp, recording off",
        ("model", "rk4/numpy", "rk4/ivp", "exact/rk4"),
        tuple(rows),
    )


def _batch_tables(models, runs: int, dur: float, rounds: int = ROUNDS) -> Iterator[Table]:
    """Batch throughput: on one and two threads, run by run against lanes, and a lane step
    on one core against the lean numba zero-order hold's single run, timed in the same
    rounds as the batches (a shared machine's speed drifts by 2 x between a script's parts);
    every rate of the second table the best of ``rounds`` alternating rounds."""
    one = batch_rate(1, runs, dur, lanes=False)
    two = batch_rate(2, runs, dur, lanes=False)
    yield Table(
        f"a batch of {runs} quarter-car RK4 runs of {dur:g} s, each on its own",
        ("threads", "runs/s", "against 1 thread"),
        (("1", _g(one), "1.00"), ("2", _g(two), f"{two / one:.2f}")),
    )
    zoh = {c: CONTENDERS[c] for c in ("numba zoh", "numba zoh fm")}
    header, rows, steps = None, [], round(dur / DT)
    for name in models:
        for method in ("exact", "rk4"):
            rates = lane_rates(MODELS[name](), runs, dur, method, rounds, zoh)
            single = {c: rates.pop(c) for c in zoh}
            header = header or ("model", *rates, "lanes/runs", "lanes/zoh", "lanes/zoh fm")
            r = list(rates.values())
            per_core = r[1] * steps
            cells = [*map(_g, r), f"{r[1] / r[0]:.2f}", f"{per_core / single['numba zoh']:.2f}"]
            cells.append(f"{per_core / single['numba zoh fm']:.2f}")
            rows.append((f"{name} {method}", *cells))
    yield Table(
        f"batches of {runs} runs of {dur:g} s (road seeds differ), runs/s, best of {rounds} "
        "alternating rounds; runs: each on its own; lanes: eight runs per SIMD group; "
        "lanes/zoh: the lanes' steps/s on one thread against numba's ZOH single run, timed "
        "in the same rounds",
        header,
        tuple(rows),
    )


if __name__ == "__main__":
    raise SystemExit(main())
