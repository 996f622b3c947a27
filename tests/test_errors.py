"""Bad input gets a typed error naming the argument; no input aborts the process."""

import subprocess
import sys

import numpy as np
import pytest

import suspension as s
from suspension import delays, roads


def run(controller=None, road=None, duration=1.0, dt=1e-3, delay=None, model=None, **kw):
    return s.simulate(
        model or s.QuarterCar(),
        controller or s.Passive(),
        road or roads.Bump(),
        duration,
        dt,
        delay,
        **kw,
    )


@pytest.mark.parametrize(
    "K",
    [np.zeros((4, 1)), np.zeros((1, 5)), np.zeros((2, 4))],
)
def test_gain_of_the_wrong_shape(K):
    with pytest.raises(s.ControllerError, match=r"^K: expected a gain of shape \(1, 4\)"):
        run(s.StateFeedback(K))


def test_bad_gains_and_limits():
    with pytest.raises(s.ControllerError, match="^K: expected finite"):
        s.StateFeedback([[0.0, np.nan, 0.0, 0.0]])
    with pytest.raises(s.ControllerError, match="^K: expected an array of real numbers"):
        s.StateFeedback([["a", 1, 2, 3]])
    with pytest.raises(s.ControllerError, match="^K: expected a 2-D"):
        s.StateFeedback(np.zeros((1, 4, 1)))
    with pytest.raises(s.ControllerError, match="^u_max"):
        run(s.StateFeedback(np.zeros((1, 4)), u_max=-5))
    with pytest.raises(s.ControllerError, match="^K: expected a gain of shape \\(2, 8\\)"):
        run(s.StateFeedback(np.zeros((1, 4))), model=s.HalfCar())


@pytest.mark.parametrize(
    "kw, name",
    [
        (dict(dt=0.0), "dt"),
        (dict(dt=-1e-3), "dt"),
        (dict(dt=float("nan")), "dt"),
        (dict(duration=0.0), "duration"),
        (dict(duration=float("inf")), "duration"),
        (dict(duration=1.0005), "duration"),
        (dict(substeps=0), "substeps"),
        (dict(record_every=-1), "record_every"),
        (dict(x0=[0.0, 0.0]), "x0"),
        (dict(x0=[0.0, 0.0, np.inf, 0.0]), "x0"),
        (dict(divergence_limit=0.0), "divergence_limit"),
    ],
)
def test_bad_settings(kw, name):
    with pytest.raises(s.SettingsError, match=f"^{name}"):
        run(**kw)


def test_bad_delays():
    with pytest.raises(s.DelayError, match="above its delay_max"):
        run(delay=delays.Constant(6e-3, delay_max=5e-3))
    with pytest.raises(s.DelayError, match="above its delay_max"):
        run(delay=delays.Sinusoidal(1e-3, 4e-3, 1, absolute=True, delay_max=4.5e-3))
    with pytest.raises(s.DelayError, match="non-negative"):
        run(delay=delays.Sinusoidal(1e-3, 4e-3, 1))
    with pytest.raises(s.DelayError, match="non-negative"):
        run(delay=-2e-3)
    with pytest.raises(s.DelayError, match="^values: expected one sample per output step"):
        run(delay=delays.Sampled(None, np.ones(500)))
    with pytest.raises(s.DelayError, match="^values: expected one sample per output step"):
        run(delay=delays.Sampled(None, np.ones(1002)))
    with pytest.raises(s.DelayError, match=r"span \[0, 0.5\] s but the run spans \[0, 1\] s"):
        run(delay=delays.Sampled(np.linspace(0, 0.5, 11), np.ones(11)))
    # samples beyond the run are legitimate (a measured delay longer than the run)
    assert run(delay=delays.Sampled(np.linspace(0, 2, 11), np.full(11, 2e-3))).duration == 1.0
    with pytest.raises(s.DelayError, match="strictly increasing"):
        run(delay=delays.Sampled([0.0, 0.5, 0.5, 1.0], [1, 1, 1, 1]))
    with pytest.raises(s.DelayError, match="^delay"):
        run(delay="5 ms")
    ok = run(delay=delays.Sampled(None, np.full(1001, 2e-3)))
    assert ok.u_applied.shape == (1001, 1)


def test_bad_roads():
    with pytest.raises(s.RoadError, match="^length"):
        run(road=roads.Bump(0.1, -2, 10))
    with pytest.raises(s.RoadError, match="^speed"):
        run(road=roads.Bump(0.1, 2, 0))
    with pytest.raises(s.RoadError, match="^g_q"):
        run(road=roads.RandomRoad(-1e-6, 20))
    with pytest.raises(s.RoadError, match="^seed"):
        run(road=roads.RandomRoad(16e-6, 20, seed=-1))
    with pytest.raises(s.RoadError, match="^convention"):
        run(road=roads.RandomRoad(16e-6, 20, convention="iso"))
    with pytest.raises(s.RoadError, match="^speed_kmh"):
        run(road=roads.SineSum(), model=s.HalfCar())
    with pytest.raises(s.RoadError, match="^n_max"):
        run(road=roads.SpatialRandomRoad(16e-6, 20, n_min=1.0, n_max=0.5))
    with pytest.raises(s.RoadError, match="^grade"):
        roads.iso8608("Z")


def test_bad_mass_schedules():
    with pytest.raises(s.ModelError, match=r"^m_s: samples span"):
        run(model=s.QuarterCar(m_s=s.SampledMass([0.0, 0.5], [900.0, 1000.0])))
    with pytest.raises(s.ModelError, match="^SampledMass: expected positive mass samples"):
        s.QuarterCar(m_u=s.SampledMass([0.0, 1.0], [100.0, -1.0]))


def test_error_classes():
    assert issubclass(s.SimulationError, RuntimeError)
    for cls in (s.ModelError, s.RoadError, s.DelayError, s.ControllerError, s.SettingsError):
        assert issubclass(cls, ValueError) and issubclass(cls, s.SuspensionError)


def test_hostile_input_never_aborts_the_process():
    """Runs a salvo of bad calls in a child process: it must exit normally."""
    code = r"""
import numpy as np, suspension as s
from suspension import roads, delays
bad = [
    lambda: s.simulate(s.QuarterCar(), s.StateFeedback(np.full((1, 4), 1e300)), roads.Bump(), 1.0),
    lambda: s.simulate(s.FullCar(), s.StateFeedback(np.zeros((4, 14))), roads.Bump(), 1.0, 0.5),
    lambda: s.simulate(s.QuarterCar(), None, roads.Bump(), 1e-3, 1e-3),
    lambda: s.simulate(s.QuarterCar(), None, roads.Bump(1e300, 1e-300, 1e300), 1.0),
    lambda: s.simulate(s.QuarterCar(), None, roads.RandomRoad(1e300, 1e300), 1.0),
    lambda: s.simulate(s.QuarterCar(m_s=1e-300), None, roads.Bump(), 1.0),
    lambda: s.simulate(s.QuarterCar(), None, roads.Bump(), 1.0, delay=delays.Constant(1e9)),
    lambda: s.simulate_batch(s.QuarterCar(), None, roads.Bump(), 1.0, n_runs=3, threads=1000),
]
for f in bad:
    try:
        f()
    except (s.SuspensionError, ValueError) as e:
        pass
print("survived")
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "survived"
