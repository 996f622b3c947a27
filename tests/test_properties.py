"""Property-based tests (hypothesis): any input to a public constructor or to ``simulate`` gives
a result or a typed ``SuspensionError``, never another exception; what is accepted is usable,
and a seeded run is deterministic.

The draws mix plausible values (near the defaults, so that many inputs are accepted and the
accepted objects are exercised) with hostile ones (strings, None, complex numbers, NaN,
infinities, huge integers, arrays of the wrong shape). The runs are short: the durations and
steps drawn keep every simulation below a few thousand steps. The examples drawn are set by
the hypothesis profile (tests/conftest.py)."""

import inspect
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import suspension as s
from suspension import delays, roads

HOSTILE = st.one_of(
    st.text(max_size=4),
    st.none(),
    st.complex_numbers(allow_nan=True, allow_infinity=True),
    st.booleans(),
    st.integers(min_value=-(2**80), max_value=2**80),
    st.floats(allow_nan=True, allow_infinity=True),
    st.lists(st.floats(allow_nan=True), max_size=3),
    st.just(np.float32(1.5)),
    st.just(np.int64(3)),
    st.just(object()),
)
"""Any value, whatever it should be."""


@st.composite
def mostly(draw, plausible, *rare, weight: int = 8):
    """A draw from ``plausible`` ``weight`` times in ``weight + len(rare)``, else from one of
    the ``rare`` strategies (``st.one_of`` weighs its branches alike, however repeated)."""
    k = draw(st.sampled_from(range(weight + len(rare))))
    return draw(plausible if k < weight else rare[k - weight])


def around(value: float) -> st.SearchStrategy:
    """Plausible values of a parameter whose default is ``value``: of its sign, within a
    factor of ten of it."""
    if not value:
        return st.floats(min_value=0.0, max_value=1.0)
    lo, hi = sorted((0.1 * value, 10.0 * value))
    return st.one_of(st.floats(min_value=lo, max_value=hi), st.just(value))


EDGE = st.sampled_from([0.0, -1.0, 1e300, -1e-300, 5e-324])
"""Numbers at or beyond the edge of most ranges."""


def argument(default) -> st.SearchStrategy:
    """A value for an argument with this default: mostly plausible, sometimes at an edge,
    sometimes hostile (so that a draw of several arguments is accepted often enough)."""
    if isinstance(default, bool):
        plausible = st.booleans()
    elif isinstance(default, int | float):
        plausible = around(float(default))
    else:
        plausible = st.just(default)
    return mostly(plausible, EDGE, HOSTILE)


def keywords(cls, **defaults) -> st.SearchStrategy:
    """Keyword arguments for ``cls``: each parameter drawn from ``argument`` of its default
    (or of the value given here for parameters without one), or left out."""
    fields = {}
    for name, p in inspect.signature(cls).parameters.items():
        default = defaults.get(name, p.default)
        if default is inspect.Parameter.empty:
            continue
        fields[name] = argument(default)
    return st.fixed_dictionaries({}, optional=fields)


def built(cls, kwargs):
    """``cls(**kwargs)``, or None when a typed error refused the input."""
    try:
        return cls(**kwargs)
    except s.SuspensionError as e:
        assert str(e), f"{cls.__name__}: an error without a message"
        return None


# ----------------------------------------------------------------------------- constructors


@pytest.mark.parametrize("car", [s.QuarterCar, s.HalfCar, s.FullCar])
@given(data=st.data())
def test_cars_are_built_or_refused(car, data):
    kwargs = data.draw(keywords(car))
    model = built(car, kwargs)
    if model is not None:
        A = model.state_space().A
        assert np.all(np.isfinite(A))


RANDOM_ROAD = {"g_q": 256e-6, "speed_kmh": 72.0}
"""The required arguments of the random roads, drawn around these values."""


def usable_road(road):
    """An accepted road gives a quarter car a finite disturbance, or a typed error (a noise
    sampled every 1e-256 s is a valid road whose samples no run can draw)."""
    if road is None:
        return
    try:
        w = road.signal(np.linspace(0.0, 0.1, 11), s.QuarterCar())
    except s.RoadError as e:
        assert str(e)
        return
    assert np.all(np.isfinite(w))


@pytest.mark.parametrize("cls", [roads.Bump, roads.RandomRoad, roads.SpatialRandomRoad])
@given(data=st.data())
def test_roads_are_built_or_refused(cls, data):
    required = {k: v for k, v in RANDOM_ROAD.items() if k in inspect.signature(cls).parameters}
    kwargs = {**required, **data.draw(keywords(cls, **required))}
    usable_road(built(cls, kwargs))


@st.composite
def samples(draw, low: float = 0.0, high: float = 1.0):
    """(t, values) of a sampled signal: mostly increasing times with values in [low, high] of
    the same length, sometimes of another length, unsorted, or hostile."""
    n = draw(st.integers(min_value=0, max_value=6))
    times = draw(st.lists(st.floats(0.0, 10.0), min_size=n, max_size=n, unique=True))
    t = np.array(sorted(times) if draw(st.sampled_from(range(5))) else times)
    m = n if draw(st.sampled_from(range(5))) else draw(st.integers(0, 6))
    values = np.array(draw(st.lists(st.floats(low, high), min_size=m, max_size=m)))
    t = draw(mostly(st.just(t), HOSTILE))
    values = draw(mostly(st.just(values), HOSTILE))
    return t, values


@given(road=samples(-0.1, 0.1), mass=samples(800.0, 1100.0), delay=samples(0.0, 0.02))
def test_sampled_roads_masses_and_delays_are_built_or_refused(road, mass, delay):
    usable_road(built(roads.SampledRoad, {"t": road[0], "w": road[1]}))
    built(s.SampledMass, {"t": mass[0], "values": mass[1]})
    built(delays.Sampled, {"t": delay[0], "values": delay[1]})


SCHEDULES = {
    delays.Constant: {"delay": 0.01},
    delays.Sinusoidal: {"offset": 0.01, "amplitude": 0.005},
    s.SinusoidalMass: {"offset": 973.0, "amplitude": 50.0},
}
"""Delays and mass schedules with the values their required arguments are drawn around."""


@pytest.mark.parametrize("cls", list(SCHEDULES))
@given(data=st.data())
def test_delays_and_mass_schedules_are_built_or_refused(cls, data):
    kwargs = {**SCHEDULES[cls], **data.draw(keywords(cls, **SCHEDULES[cls]))}
    built(cls, kwargs)


GAINS = st.one_of(
    hnp.arrays(
        np.float64,
        hnp.array_shapes(min_dims=1, max_dims=3, max_side=5),
        elements=st.floats(allow_nan=True, allow_infinity=True, width=64),
    ),
    hnp.arrays(np.complex128, (1, 4)),
    HOSTILE,
)


@given(K=GAINS, u_max=st.one_of(around(1500.0), HOSTILE))
def test_state_feedback_is_built_or_refused(K, u_max):
    law = built(s.StateFeedback, {"K": K, "u_max": u_max})
    if law is not None:
        assert np.all(np.isfinite(law.K)) and np.isrealobj(law.K)


@st.composite
def generators(draw):
    """Rate matrices: mostly valid (rates >= 0, rows summing to zero), sometimes with one entry
    replaced by any float, sometimes not square, sometimes hostile."""
    n = draw(st.integers(min_value=1, max_value=4))
    rates = np.array(draw(st.lists(st.floats(0.0, 10.0), min_size=n * n, max_size=n * n)))
    xi = rates.reshape(n, n)
    np.fill_diagonal(xi, 0.0)
    np.fill_diagonal(xi, -xi.sum(axis=1))
    kind = draw(st.sampled_from(range(10)))
    if kind == 7:
        i, j = draw(st.integers(0, n - 1)), draw(st.integers(0, n - 1))
        xi[i, j] = draw(st.floats(allow_nan=True, allow_infinity=True))
    if kind == 8:
        xi = xi[:, :-1]
    if kind == 9:
        return draw(HOSTILE)
    return xi


MODE = mostly(
    st.tuples(st.floats(0.0, 0.5), st.floats(0.5, 1.0)),
    st.tuples(st.floats(allow_nan=True), st.floats(allow_nan=True)),
    HOSTILE,
)
"""An effectiveness interval of one mode."""


@given(
    data=st.data(),
    generator=generators(),
    horizon=mostly(st.floats(min_value=0.0, max_value=10.0), EDGE, HOSTILE),
    initial_mode=mostly(st.integers(0, 3), st.integers(-2, 5), HOSTILE),
    effectiveness=st.one_of(
        st.sampled_from(["low", "mid", "high", "uniform", ("sinusoid", 2.0)]),
        st.floats(-0.5, 1.5),
        HOSTILE,
    ),
)
def test_markov_faults_are_built_or_refused(data, generator, horizon, initial_mode, effectiveness):
    n = len(generator) if isinstance(generator, np.ndarray) else 1
    modes = tuple(data.draw(MODE) for _ in range(n))
    kwargs = {
        "generator": generator,
        "modes": modes,
        "initial_mode": initial_mode,
        "effectiveness": effectiveness,
    }
    faults = built(s.MarkovFaults, kwargs)
    if faults is None:
        return
    assert math.isclose(float(np.sum(faults.stationary_distribution())), 1.0, rel_tol=1e-9)
    try:
        times, path = faults.sample_path(horizon)
    except s.SuspensionError as e:
        assert str(e)
        return
    assert np.all(np.diff(times) >= 0) and np.all((0 <= path) & (path < n))


# ----------------------------------------------------------------------------- simulate

SHORT = mostly(st.floats(min_value=0.0, max_value=0.3), EDGE, HOSTILE)
"""Durations of at most 0.3 s (and edge and hostile values)."""

STEPS = mostly(st.floats(min_value=2e-4, max_value=0.05), EDGE, HOSTILE)
"""Integration steps of at least 0.2 ms: at most 1500 steps per run (and edge and hostile
values; an edge step of 5e-324 s is refused by the memory budget or as absurd work)."""

SMALL_INT = mostly(st.integers(-1, 12), HOSTILE)

ROADS = mostly(
    st.sampled_from(
        [
            None,
            roads.Flat(),
            roads.Bump(0.06, 5.0, 30.0),
            roads.RandomRoad(256e-6, 72.0, seed=1),
            roads.SpatialRandomRoad(256e-6, 72.0, seed=2, count=20),
        ]
    ),
    st.sampled_from(["bump", 3.0, roads.Bump]),
)

GAIN = [[-2.6e3, 1.0e3, 2.0e4, -1.0e3]]
"""A stabilising state feedback of the quarter car (a Theorem 3.1 design, rounded)."""

CONTROLLERS = mostly(
    st.sampled_from([None, s.Passive(), s.StateFeedback(GAIN), s.StateFeedback(GAIN, u_max=1.5e3)]),
    st.sampled_from(["passive", GAIN, s.StateFeedback([[1.0, 2.0]]), s.HalfCar()]),
)

DELAYS = mostly(
    st.sampled_from(
        [None, delays.NoDelay(), delays.Constant(0.005), delays.Sinusoidal(0.01, 0.005)]
    ),
    st.floats(min_value=-0.01, max_value=0.02),
    EDGE,
    HOSTILE,
    weight=4,
)


@given(
    controller=CONTROLLERS,
    road=ROADS,
    duration=SHORT,
    dt=STEPS,
    delay=DELAYS,
    substeps=SMALL_INT,
    record_every=SMALL_INT,
    method=mostly(st.sampled_from(["rk4", "exact"]), st.just("euler"), HOSTILE),
)
def test_simulate_gives_a_result_or_a_typed_error(
    controller, road, duration, dt, delay, substeps, record_every, method
):
    try:
        result = s.simulate(
            s.QuarterCar(),
            controller,
            road,
            duration,
            dt,
            delay,
            substeps=substeps,
            record_every=record_every,
            method=method,
        )
    except s.SuspensionError as e:
        assert str(e)
        return
    for value in result.rms().values():
        assert math.isfinite(value)


@given(
    seed=st.integers(min_value=0, max_value=2**64 - 1),
    threads=st.integers(min_value=1, max_value=4),
    lanes=st.booleans(),
)
def test_seeded_batches_are_deterministic(seed, threads, lanes):
    road = roads.RandomRoad(256e-6, 72.0, seed=seed)
    alone = s.simulate_batch(s.QuarterCar(), s.Passive(), road, 0.2, n_runs=3, threads=1)
    other = s.simulate_batch(
        s.QuarterCar(), s.Passive(), road, 0.2, n_runs=3, threads=threads, lanes=lanes
    )
    assert [r.rms() for r in alone] == [r.rms() for r in other]


@given(
    n_runs=st.one_of(st.integers(min_value=-3, max_value=5), HOSTILE),
    threads=st.one_of(st.integers(min_value=-1, max_value=5), HOSTILE),
    errors=st.one_of(st.sampled_from(["raise", "return"]), HOSTILE),
)
def test_simulate_batch_gives_results_or_a_typed_error(n_runs, threads, errors):
    try:
        results = s.simulate_batch(
            s.QuarterCar(),
            s.Passive(),
            roads.Bump(0.06, 5.0, 30.0),
            0.1,
            n_runs=n_runs,
            threads=threads,
            errors=errors,
        )
    except s.SuspensionError as e:
        assert str(e)
        return
    assert len(results) == (1 if n_runs is None else n_runs)


# ----------------------------------------------------------------------- valid inputs accepted
# The draws above accept a constructor that refuses everything; these draw only valid inputs
# and assert each is accepted and usable.


def scaled(value: float) -> st.SearchStrategy:
    """A valid value of a positive parameter: within a factor of two of ``value``."""
    return st.floats(min_value=0.5 * value, max_value=2.0 * value)


def valid_car(car) -> st.SearchStrategy:
    """A car's every parameter within a factor of two of the thesis's value (zero where the
    thesis has zero)."""
    return st.fixed_dictionaries(
        {p.name: scaled(p.default) if p.default else st.just(0.0) for p in car.PARAMETERS}
    )


@pytest.mark.parametrize("car", [s.QuarterCar, s.HalfCar, s.FullCar])
@given(data=st.data())
def test_every_plausible_car_is_accepted(car, data):
    model = car(**data.draw(valid_car(car)))
    ss = model.state_space()
    assert all(np.all(np.isfinite(getattr(ss, m))) for m in ("A", "B", "B1", "C1", "C2"))
    one = getattr(model, "static_tyre_load", None)
    loads = np.atleast_1d(one() if one else model.static_tyre_loads())
    assert np.all(np.isfinite(loads)) and np.all(loads > 0)


@st.composite
def increasing_samples(draw, low: float, high: float):
    """(t, values): 2-6 strictly increasing times from 0 spanning at least 1 s and values in
    [low, high]."""
    steps = draw(st.lists(st.floats(0.05, 2.0), min_size=1, max_size=5))
    t = np.concatenate([[0.0], np.cumsum(steps)])
    t[-1] = max(t[-1], 1.0)
    values = draw(st.lists(st.floats(low, high), min_size=t.size, max_size=t.size))
    return t, np.array(values)


@given(
    bump=st.tuples(st.floats(1e-3, 0.3), st.floats(0.1, 20.0), st.floats(1.0, 150.0)),
    random=st.tuples(st.floats(1e-6, 1e-3), st.floats(1.0, 150.0), st.integers(0, 2**63 - 1)),
    sampled=increasing_samples(-0.5, 0.5),
)
def test_every_valid_road_is_accepted_and_drives_a_car(bump, random, sampled):
    for road in (
        roads.Bump(*bump),
        roads.RandomRoad(*random),
        roads.SpatialRandomRoad(*random),
        roads.SampledRoad(*sampled),
    ):
        w = road.signal(np.linspace(0.0, 1.0, 11), s.QuarterCar())
        assert w.shape == (11, 1) and np.all(np.isfinite(w))


@given(
    constant=st.floats(0.0, 0.05),
    sinusoid=st.tuples(st.floats(0.0, 0.02), st.floats(0.0, 1.0), st.floats(0.1, 10.0)),
    sampled=increasing_samples(0.0, 0.02),
    mass=st.tuples(st.floats(500.0, 1500.0), st.floats(0.0, 0.9), st.floats(0.1, 10.0)),
    masses=increasing_samples(500.0, 1500.0),
)
def test_every_valid_delay_and_mass_schedule_is_accepted(constant, sinusoid, sampled, mass, masses):
    offset, fraction, omega = sinusoid
    delays.Constant(constant)
    delays.Sinusoidal(offset, fraction * offset, omega)
    delays.Sampled(*sampled)
    offset, fraction, omega = mass
    car = s.QuarterCar(
        m_s=s.SinusoidalMass(offset, fraction * offset, omega), m_u=s.SampledMass(*masses)
    )
    assert np.all(np.isfinite(car.state_space(t=0.5).A))


@given(
    K=hnp.arrays(np.float64, (1, 4), elements=st.floats(-1e5, 1e5)),
    u_max=st.one_of(st.none(), st.floats(1.0, 1e5)),
    rates=st.lists(st.floats(0.01, 10.0), min_size=6, max_size=6),
    modes=st.lists(st.tuples(st.floats(0.0, 0.5), st.floats(0.5, 1.0)), min_size=3, max_size=3),
    seed=st.integers(0, 2**63 - 1),
)
def test_every_valid_law_and_fault_chain_is_accepted(K, u_max, rates, modes, seed):
    law = s.StateFeedback(K, u_max)
    np.testing.assert_array_equal(law.K, K)
    generator = np.zeros((3, 3))
    generator[~np.eye(3, dtype=bool)] = rates
    np.fill_diagonal(generator, -generator.sum(axis=1))
    faults = s.MarkovFaults(generator, tuple(modes), seed=seed)
    # a gain of at most 100 N/m (N s/m) cannot destabilise the car within the 0.05 s run
    gentle = s.StateFeedback(1e-3 * K, u_max)
    res = s.simulate(s.QuarterCar(), gentle, roads.Bump(), 0.05, faults=faults)
    assert np.isfinite(res.rms()["body_acceleration"])
