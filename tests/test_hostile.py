"""Hostile inputs, by area: every bad value of every argument gets the typed error of its area,
naming the argument, before any work; the inputs that once killed or hung the interpreter run in
child processes and end with a typed error; legitimate inputs of unusual types are accepted."""

import inspect
import math
import subprocess
import sys

import numpy as np
import pytest

import suspension as s
from suspension import delays, roads, synthesis
from suspension import thesis as T

NOT_NUMBERS = [
    ("a string", "973"),
    ("None", None),
    ("a complex number", 1 + 2j),
    ("a bool", True),
    ("a list", [1.0]),
    ("NaN", math.nan),
    ("infinity", math.inf),
]
NOT_POSITIVE = [("zero", 0.0), ("a negative number", -1.0)]
NEGATIVE = [("a negative number", -1.0)]
NOT_INTEGERS = [
    ("a string", "3"),
    ("None", None),
    ("a float", 2.5),
    ("a bool", True),
    ("a huge integer", 2**70),
]
NOT_BOOLEANS = [("a string", "yes"), ("an integer", 1), ("None", None)]
NOT_CHOICES = [("an unknown name", "bogus"), ("None", None), ("a number", 3)]

# (area, what is built or called, its arguments, the argument tried, the kind of value it takes)
ARGUMENTS = []


OPTIONAL = set()
"""(call, argument) pairs for which None is legitimate (a default: no limit, no delay)."""


def argument(area, call, base, name, kind, error, named=None, optional=False):
    ARGUMENTS.append((area, call, base, name, kind, error, named or name))
    if optional:
        OPTIONAL.add((call, name))


def _car_parameters(cls, non_negative):
    for name in inspect.signature(cls).parameters:
        kind = "non_negative" if name in non_negative else "positive"
        argument("models", cls, {}, name, kind, s.ModelError)


_car_parameters(s.QuarterCar, {"c_s", "c_t"})
_car_parameters(s.HalfCar, {"c_sf", "c_sr"})
_car_parameters(s.FullCar, {"c_sf", "c_sr"})
for name in ("offset", "amplitude", "omega", "phase"):
    argument(
        "models", s.SinusoidalMass, dict(offset=973, amplitude=100), name, "number", s.ModelError
    )

BUMP = dict(height=0.06, length=5, speed_kmh=30)
argument("roads", roads.Bump, BUMP, "height", "number", s.RoadError)
argument("roads", roads.Bump, BUMP, "length", "positive", s.RoadError)
argument("roads", roads.Bump, BUMP, "speed_kmh", "positive", s.RoadError)
NOISE = dict(g_q=64e-6, speed_kmh=20)
for name in ("g_q", "sample_dt"):
    argument("roads", roads.RandomRoad, NOISE, name, "positive", s.RoadError)
argument("roads", roads.RandomRoad, NOISE, "speed_kmh", "positive", s.RoadError)
argument("roads", roads.RandomRoad, NOISE, "seed", "seed", s.RoadError)
argument("roads", roads.RandomRoad, NOISE, "convention", "choice", s.RoadError)
argument("roads", roads.RandomRoad, NOISE, "independent_tracks", "boolean", s.RoadError)
for name in ("g_q", "n_min", "n_max"):
    argument("roads", roads.SpatialRandomRoad, NOISE, name, "positive", s.RoadError)
argument("roads", roads.SpatialRandomRoad, NOISE, "waviness", "number", s.RoadError)
argument("roads", roads.SpatialRandomRoad, NOISE, "seed", "seed", s.RoadError)
argument("roads", roads.SpatialRandomRoad, NOISE, "count", "count", s.RoadError)
argument("roads", roads.SineSum, {}, "speed_kmh", "positive", s.RoadError, optional=True)

argument("delays", delays.Constant, dict(delay=0.01), "delay", "non_negative", s.DelayError)
argument(
    "delays",
    delays.Constant,
    dict(delay=0.01),
    "delay_max",
    "non_negative",
    s.DelayError,
    optional=True,
)
SINE = dict(offset=5e-3, amplitude=1e-3)
for name in ("offset", "amplitude", "omega"):
    argument("delays", delays.Sinusoidal, SINE, name, "number", s.DelayError)
argument("delays", delays.Sinusoidal, SINE, "absolute", "boolean", s.DelayError)

argument(
    "controllers",
    s.StateFeedback,
    dict(K=T.K_4_33),
    "u_max",
    "positive",
    s.ControllerError,
    optional=True,
)
SLIDING = dict(gains=T.K_6_4, mass_ranges=T.RANGES_6_4, G=-T.SURFACE_6_18)
for name in ("lambda_", "eta", "boundary_layer"):
    argument(
        "controllers",
        s.SlidingMode,
        SLIDING,
        name,
        "positive",
        s.ControllerError,
        optional=name != "lambda_",
    )
argument("controllers", s.SlidingMode, SLIDING, "delta0", "non_negative", s.ControllerError)
argument("controllers", s.SlidingMode, SLIDING, "clamp", "boolean", s.ControllerError)
FUZZY = dict(gains=T.K_5_29, mass_ranges=T.RANGES_5_5)
argument("controllers", s.FuzzyStateFeedback, FUZZY, "clamp", "boolean", s.ControllerError)
argument(
    "controllers",
    s.FuzzyStateFeedback,
    FUZZY,
    "u_max",
    "positive",
    s.ControllerError,
    optional=True,
)
FAULTS = dict(generator=T.GENERATOR_4_4, modes=T.MODES_4_35)
argument("faults", s.MarkovFaults, FAULTS, "initial_mode", "integer", s.ControllerError)
argument("faults", s.MarkovFaults, FAULTS, "seed", "seed", s.ControllerError)


def simulate(**kw):
    return s.simulate(s.QuarterCar(), None, roads.Bump(), **{"duration": 0.1, **kw})


def batch(**kw):
    return s.simulate_batch(s.QuarterCar(), None, roads.Bump(), **{"duration": 0.1, **kw})


for name in ("duration", "dt", "divergence_limit"):
    argument("settings", simulate, {}, name, "positive", s.SettingsError)
argument("settings", simulate, {}, "substeps", "count", s.SettingsError)
argument("settings", simulate, {}, "record_every", "integer", s.SettingsError)
argument("settings", simulate, {}, "memory_budget", "count", s.SettingsError, optional=True)
argument("settings", simulate, {}, "method", "choice", s.SettingsError)
argument("settings", simulate, {}, "stroke_limit", "positive", s.ModelError, optional=True)
argument("settings", simulate, {}, "tyre_rows", "choice", s.ModelError, optional=True)
argument("settings", batch, {}, "n_runs", "integer", s.SettingsError, optional=True)
argument("settings", batch, {}, "threads", "integer", s.SettingsError, optional=True)
argument("settings", batch, {}, "seed_runs", "boolean", s.SettingsError)
argument("settings", batch, {}, "lanes", "boolean", s.SettingsError)
argument("settings", batch, {}, "errors", "choice", s.SettingsError)

QUARTER = s.QuarterCar()
SF = dict(plant=QUARTER, u_max=1500)
for name in ("u_max", "rho", "margin"):
    argument("synthesis", syn_sf := synthesis.state_feedback, SF, name, "positive", s.SettingsError)
OF = dict(plant=QUARTER, C=T.MEASUREMENT_3_77, u_max=2000, delay_max=0.01)
for name in ("u_max", "delay_max", "theta_r", "s_bound", "rho", "margin"):
    argument(
        "synthesis",
        synthesis.output_feedback,
        OF,
        name,
        "positive",
        s.SettingsError,
        optional=name in ("delay_max", "s_bound"),
    )
argument("synthesis", synthesis.output_feedback, OF, "mu", "fraction", s.SettingsError)
DP = dict(plant=QUARTER, delay_min=1e-3, delay_max=5e-3)
for name in ("delay_min", "delay_max", "rho", "force_scale", "margin"):
    argument(
        "synthesis",
        synthesis.delay_partitioned_state_feedback,
        DP,
        name,
        "positive",
        s.SettingsError,
    )
argument(
    "synthesis",
    synthesis.delay_partitioned_state_feedback,
    DP,
    "partitions",
    "count",
    s.SettingsError,
)
argument(
    "synthesis", synthesis.delay_partitioned_state_feedback, DP, "solver", "choice", s.SettingsError
)
FZ = dict(plant=QUARTER, mass_ranges=T.RANGES_5_5, delay_max=0.01, mu=0.1)
for name in ("delay_max", "rho", "margin", "force_scale"):
    argument("synthesis", synthesis.fuzzy_state_feedback, FZ, name, "positive", s.SettingsError)
argument("synthesis", synthesis.fuzzy_state_feedback, FZ, "mu", "fraction", s.SettingsError)
FT = dict(plant=QUARTER, u_max=1500, **FAULTS)
for name in ("u_max", "rho", "margin"):
    argument(
        "synthesis", synthesis.fault_tolerant_state_feedback, FT, name, "positive", s.SettingsError
    )

BAD = {
    "number": NOT_NUMBERS,
    "positive": NOT_NUMBERS + NOT_POSITIVE,
    "non_negative": NOT_NUMBERS + NEGATIVE,
    "fraction": NOT_NUMBERS + NEGATIVE + [("one", 1.0)],
    "integer": NOT_INTEGERS + [("a negative integer", -1)],
    "count": NOT_INTEGERS + [("zero", 0), ("a negative integer", -1)],
    "seed": NOT_INTEGERS[:4] + [("2**64", 2**64), ("a negative integer", -1)],
    "boolean": NOT_BOOLEANS,
    "choice": NOT_CHOICES,
}

CASES = [
    pytest.param(
        call, {**base, name: value}, error, named, id=f"{area}-{call.__name__}-{name}-{what}"
    )
    for area, call, base, name, kind, error, named in ARGUMENTS
    for what, value in BAD[kind]
    if not (value is None and (call, name) in OPTIONAL)
]


def test_the_table_is_large_and_covers_every_area():
    assert len(CASES) >= 300
    assert {a[0] for a in ARGUMENTS} == {
        "models",
        "roads",
        "delays",
        "controllers",
        "faults",
        "settings",
        "synthesis",
    }


@pytest.mark.parametrize("call, kwargs, error, named", CASES)
def test_a_bad_value_gets_the_typed_error_naming_its_argument(call, kwargs, error, named):
    with pytest.raises(error, match=rf"^{named}\b"):
        call(**kwargs)


OBJECTS = [
    (lambda: s.simulate("quarter", None, roads.Bump(), 1.0), s.SettingsError, "plant"),
    (lambda: s.simulate(QUARTER, "lqr", roads.Bump(), 1.0), s.SettingsError, "controller"),
    (lambda: s.simulate(QUARTER, None, "bump", 1.0), s.SettingsError, "road"),
    (lambda: s.simulate(QUARTER, None, roads.Bump(), 1.0, delay="20 ms"), s.DelayError, "delay"),
    (lambda: s.simulate(QUARTER, None, roads.Bump(), 1.0, faults="on"), s.SettingsError, "faults"),
    (lambda: s.StateFeedback("K"), s.ControllerError, "K"),
    (lambda: s.StateFeedback(T.K_4_33 + 1j), s.ControllerError, "K"),
    (lambda: s.ModeFeedback([]), s.ControllerError, "gains"),
    (lambda: s.SampledMass([], []), s.ModelError, "SampledMass"),
    (lambda: s.SampledMass([0, 1], [900]), s.ModelError, "SampledMass"),
    (lambda: s.SampledMass([0, 1], [900, "x"]), s.ModelError, "values"),
    (lambda: roads.SampledRoad([0, 1], [[1, 2, 3]]), s.RoadError, "w"),
    (lambda: roads.SineSum(((1, 2, 3),)), s.RoadError, "components"),
    (lambda: roads.iso8608("Z"), s.RoadError, "grade"),
    (lambda: delays.Sampled([0, 0.5, 0.5], [1e-3] * 3), s.DelayError, "delay samples"),
    (
        lambda: s.MarkovFaults([[1.0, 1.0], [1.0, 1.0]], ((0.1, 0.9),) * 2),
        s.ControllerError,
        "generator",
    ),
    (lambda: s.MarkovFaults(T.GENERATOR_4_4, ((0.9, 0.1),) * 3), s.ControllerError, "modes"),
    (
        lambda: s.MarkovFaults(T.GENERATOR_4_4, T.MODES_4_35).sample_path(math.nan),
        s.SettingsError,
        "duration",
    ),
    (
        lambda: s.FuzzyStateFeedback(T.K_5_29, T.RANGES_5_5, rules=[[0, 0]] * 4),
        s.ControllerError,
        "rules",
    ),
    (
        lambda: s.FuzzyStateFeedback(T.K_5_29, T.RANGES_5_5, rules=[[0, -1]] * 4),
        s.ControllerError,
        "rules",
    ),
    (
        lambda: s.FuzzyStateFeedback(T.K_5_29, {"m_s": (1073, 873), "m_u": (104, 124)}),
        s.ControllerError,
        "mass_ranges",
    ),
    (
        lambda: synthesis.fuzzy_state_feedback(
            QUARTER, {"m_s": (1073, 873), "m_u": (104, 124)}, delay_max=0.01, mu=0.1
        ),
        s.ControllerError,
        "mass_ranges",
    ),
    (lambda: simulate().rms("bogus"), s.SettingsError, "groups"),
    (lambda: s.batch_seed(-1, 0), s.SettingsError, "seed"),
    (lambda: s.batch_seed(0, 2**64), s.SettingsError, "index"),
    (lambda: roads.Bump(0.06, 5, 0), s.RoadError, "speed_kmh"),
    (lambda: synthesis.load_design("/no/such/design.json"), s.errors.DesignFileError, "path"),
]


@pytest.mark.parametrize("call, error, named", OBJECTS)
def test_a_wrong_object_gets_a_typed_error_naming_it(call, error, named):
    with pytest.raises(error, match=rf"^{named}\b"):
        call()


def test_legitimate_inputs_of_unusual_types_are_accepted():
    car = s.QuarterCar(m_s=np.float64(973), m_u=np.int64(114))
    res = s.simulate(
        car,
        None,
        roads.Bump(),
        np.float64(0.5),
        np.float32(1e-3),
        delay=np.int64(0),
        record_every=np.int64(2),
    )
    assert res.duration == 0.5
    assert len(s.simulate_batch(car, None, roads.Bump(), 0.5, n_runs=np.int64(2))) == 2
    assert s.StateFeedback(T.K_4_33, u_max=np.float32(1500)).u_max == 1500.0


CHILD_CASES = {
    "traces of 32 GB": "s.simulate(s.QuarterCar(), None, roads.Bump(), 1e6, record_every=1)",
    "traces of 8 TB": "s.simulate(s.QuarterCar(), None, roads.Bump(), 1e9)",
    "a billion sinusoids": "roads.SpatialRandomRoad(64e-6, 20, count=10**9)",
    "a noise sample per picosecond": "s.simulate(s.QuarterCar(), None, "
    "roads.RandomRoad(64e-6, 20, sample_dt=1e-12), 1.0)",
    "a delay of 1e12 s over a long run": "s.simulate(s.QuarterCar(), None, roads.Bump(), 1e7, "
    "delay=s.delays.Constant(1e12))",
    "an endless fault path": "s.MarkovFaults(T.GENERATOR_4_4, T.MODES_4_35).sample_path(math.inf)",
    "a generator scaled by 1e9": "s.MarkovFaults(T.GENERATOR_4_4 * 1e9, T.MODES_4_35)"
    ".sample_path(100.0)",
    "rates of 1e300": "s.simulate(s.QuarterCar(), s.ModeFeedback([T.K_4_33] * 3), roads.Bump(), "
    "1.0, faults=s.MarkovFaults(T.GENERATOR_4_4 * 1e300, T.MODES_4_35))",
    "1e8 substeps": "s.simulate(s.QuarterCar(), None, roads.Bump(), 1.0, substeps=10**8)",
    "a billion runs": "s.simulate_batch(s.QuarterCar(), None, roads.Bump(), 1.0, n_runs=10**9)",
    "a noise signal to 1e9 s": "roads.RandomRoad(64e-6, 20).signal([0.0, 1e9], s.QuarterCar())",
}


@pytest.mark.parametrize("name", list(CHILD_CASES))
def test_inputs_that_once_killed_or_hung_the_interpreter_are_typed_errors(name):
    code = (
        "import math, suspension as s\nfrom suspension import roads, thesis as T\n"
        f"try:\n    {CHILD_CASES[name]}\n    print('no error')\n"
        "except s.SuspensionError as e:\n    print(type(e).__name__)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=30)
    assert done.returncode == 0, done.stderr[-500:]
    assert done.stdout.strip().endswith("Error"), (name, done.stdout)


@pytest.mark.parametrize("dt", [0, -1e-3, float("nan")])
def test_a_batch_with_a_bad_step_is_a_typed_error(dt):
    """simulate_batch(dt=0) was a ZeroDivisionError in its memory check."""
    with pytest.raises(s.SettingsError, match="^dt: expected a positive"):
        s.simulate_batch(s.QuarterCar(), None, s.roads.Bump(), 1.0, dt=dt, n_runs=2)
