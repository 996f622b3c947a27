"""The benchmark's lean numba contenders compute what ``simulate(..., record_every=0)``
returns: with the same inputs (a flat road, an initial state, a stabilising gain, the delay
1 + 4|sin t| ms), their statistics are the native run's to rounding (RK4 to 1e-12: the native
run turns the delay's sine from one evaluation every 64 points, ``delay_grid.rs``, where
numba evaluates it at every stage; the exact step also by scipy's expm against nalgebra's),
and their traces its traces. The zero-order hold
is held to the recursion it claims, written in numpy."""

import numpy as np
import pytest

import suspension as s
from suspension import analysis, bench

nb = pytest.importorskip("suspension._bench_numba")

STATISTICS = ("integral_sq", "integral", "peak", "peak_time")
STEPS = 1500


def case(model):
    ss = model.state_space()
    gain = analysis.lqr_baseline(model, 2000.0)
    x0 = 0.01 * np.random.default_rng(5).normal(size=ss.A.shape[0])
    return gain, x0


def native(model, gain, x0, method, record_every=0):
    return s.simulate(
        model,
        s.StateFeedback(gain),
        None,
        STEPS * bench.DT,
        bench.DT,
        bench.DELAY,
        x0=x0,
        method=method,
        record_every=record_every,
    )


def contender(model, method, flags, gain, x0, trace=None):
    kernel = (nb.rk4 if method == "rk4" else nb.exact)[flags]
    args = bench.numba_arguments(model, method, gain=gain, sigma=0.0, x0=x0)
    return kernel(*args, STEPS, bench.DT, 1, trace)


MODELS = {"quarter": s.QuarterCar(), "half": s.HalfCar(), "full": s.FullCar()}


@pytest.mark.parametrize("name", MODELS)
@pytest.mark.parametrize(
    "method, flags, rel",
    [
        ("rk4", "ieee", 1e-12),
        ("exact", "ieee", 1e-11),
        ("rk4", "fastmath", 1e-11),
        ("exact", "fastmath", 1e-11),
    ],
)
def test_the_contenders_statistics_are_the_native_runs(name, method, flags, rel):
    model = MODELS[name]
    gain, x0 = case(model)
    ours = native(model, gain, x0, method)
    theirs = contender(model, method, flags, gain, x0)
    for row, key in enumerate(STATISTICS[:3]):
        np.testing.assert_allclose(theirs[row], ours._stats[key], rtol=rel, atol=1e-300)
    np.testing.assert_allclose(theirs[3], ours._stats["peak_time"], atol=bench.DT)


def test_the_recording_contender_stores_the_native_trace():
    model = MODELS["half"]
    gain, x0 = case(model)
    ours = native(model, gain, x0, "rk4", record_every=1)
    trace = np.empty((STEPS + 1, bench._channels(model)))
    contender(model, "rk4", "ieee", gain, x0, trace)
    expected = np.hstack([ours.x, ours.z1, ours.z2, ours.u, ours.u_applied, ours.w])
    # each channel to 1e-12 of its largest value (a decayed state's last digits follow the
    # delay's rounding)
    scale = np.abs(expected).max(axis=0)
    assert (np.abs(trace - expected) <= 1e-12 * scale).all()


def test_the_zero_order_hold_is_its_recursion():
    """x+ = Phi x + Gamma0 f(t) + Psi0 w, with f the delayed command, and the trapezoidal
    statistics of the samples, in numpy (a flat road: w = 0)."""
    model = MODELS["quarter"]
    gain, x0 = case(model)
    ss = model.state_space()
    phi, g0, _, _ = bench._hold_matrices(ss, bench.DT)
    t = np.arange(STEPS + 1) * bench.DT
    x, commands, samples = x0.copy(), [], []
    for tk in t:
        commands.append(gain @ x)
        f = delayed_command(tk, np.array(commands))
        samples.append(np.concatenate([x, ss.C1 @ x + ss.D1 @ f, ss.C2 @ x, commands[-1], f, [0]]))
        x = phi @ x + g0 @ f
    y = np.array(samples)
    theirs = contender(model, "zoh", "ieee", gain, x0)
    np.testing.assert_allclose(theirs[0], np.trapezoid(y**2, dx=bench.DT, axis=0), rtol=1e-9)
    np.testing.assert_allclose(theirs[1], np.trapezoid(y, dx=bench.DT, axis=0), rtol=1e-9)
    np.testing.assert_allclose(theirs[2], np.abs(y).max(axis=0), rtol=1e-12)


def delayed_command(t, commands):
    """The command of t - d(t), linear between the steps' commands (zero before t = 0)."""
    tau = t - (1e-3 + 4e-3 * abs(np.sin(t)))
    if tau < 0:
        return np.zeros(commands.shape[1])
    j = int(tau / bench.DT)
    frac = tau / bench.DT - j
    return commands[j] + frac * (commands[min(j + 1, len(commands) - 1)] - commands[j])


def test_the_benchmark_times_a_contender():
    seconds = bench.numba_run(MODELS["quarter"], 0.05, "zoh", "fastmath", record=True)
    assert 0 < seconds < 60
