"""Hostile inputs the objects keep: values whose derived quantities are out of any physical
scale are refused where the car, schedule or vertex is built, naming the argument; per-axle
values given to a one-axle car are refused; kept arrays are read-only copies, their size
checked against the memory budget before anything is copied."""

import numpy as np
import pytest

import suspension as s
from suspension import delays, roads, synthesis, uncertainty
from suspension import thesis as T

QUARTER = s.QuarterCar()
BILLION = 10**9

DERIVED = [
    pytest.param(lambda: s.QuarterCar(m_s=1e308), "m_s", id="quarter m_s 1e308"),
    pytest.param(lambda: s.HalfCar(m_s=1e308), "m_s", id="half m_s 1e308"),
    pytest.param(lambda: s.FullCar(m_s=1e308), "m_s", id="full m_s 1e308"),
    pytest.param(lambda: s.HalfCar(m_ur=1e308), "m_ur", id="half m_ur 1e308"),
    pytest.param(lambda: s.FullCar(m_uf=1e308), "m_uf", id="full m_uf 1e308"),
    pytest.param(lambda: s.QuarterCar(g=1e308), "g", id="quarter g 1e308"),
    pytest.param(lambda: s.QuarterCar(m_u=1e-320), "m_u", id="quarter m_u 1e-320"),
    pytest.param(
        lambda: s.QuarterCar(m_s=s.SinusoidalMass(1e308, 1.0)), "m_s", id="sinusoidal mass"
    ),
    pytest.param(
        lambda: s.QuarterCar(m_s=s.SampledMass([0, 1], [973, 1e308])), "m_s", id="sampled mass"
    ),
    pytest.param(
        lambda: s.HalfCar(m_uf=s.SampledMass([0, 0.5, 1], [40, 1e308, 40])),
        "m_uf",
        id="sampled mass peak between samples",
    ),
]


@pytest.mark.parametrize("build, named", DERIVED)
def test_a_car_whose_derived_quantities_are_not_finite_is_refused_where_it_is_built(build, named):
    with pytest.raises(s.ModelError, match=rf"^{named}\b"):
        build()


def test_the_refused_car_says_which_quantity():
    with pytest.raises(s.ModelError, match=r"^m_s: the static tyre load \(wheel\) is inf N"):
        s.QuarterCar(m_s=1e308)
    # large but finite loads are accepted: nothing here is out of floating-point range
    assert np.isfinite(s.QuarterCar(m_s=1e300).state_space().C2).all()


MASS_RANGES = [
    pytest.param(
        lambda: uncertainty.polytope(QUARTER, {"m_s": (1, 1e308)}), s.ModelError, id="polytope"
    ),
    pytest.param(
        lambda: uncertainty.fuzzy_vertices(QUARTER, {"m_s": (1, 1e308), "m_u": (104, 124)}),
        s.ModelError,
        id="fuzzy vertices",
    ),
    pytest.param(
        lambda: synthesis.fuzzy_state_feedback(
            QUARTER, {"m_s": (1, 1e308), "m_u": (104, 124)}, delay_max=0.01, mu=0.1
        ),
        s.ModelError,
        id="fuzzy synthesis",
    ),
    pytest.param(
        lambda: synthesis.delay_partitioned_state_feedback(
            s.HalfCar(), delay_min=1e-3, delay_max=5e-3, mass_ranges={"m_uf": (1, 1e308)}
        ),
        s.ModelError,
        id="delay-partitioned polytope",
    ),
    pytest.param(
        lambda: s.simulate(
            s.HalfCar(),
            s.SlidingMode(T.K_6_4, {**T.RANGES_6_4, "m_s": (1, 1e308)}, -T.SURFACE_6_18),
            roads.Bump(),
            0.1,
        ),
        s.ControllerError,
        id="sliding-mode vertices",
    ),
]


@pytest.mark.parametrize("call, error", MASS_RANGES)
def test_mass_ranges_whose_vertex_plants_are_not_finite_are_refused(call, error):
    with pytest.raises(error, match=r"^mass_ranges\b"):
        call()


def test_a_sampled_mass_is_not_extrapolated():
    car = s.QuarterCar(m_s=s.SampledMass([0, 1], [900, 1000]))
    assert car.state_space(t=0.5).A[2, 0] == pytest.approx(-car.params["k_s"] / 950)
    with pytest.raises(s.ModelError, match=r"^m_s: t = 5 s lies outside the mass samples"):
        car.state_space(t=5.0)


PAIRS = [
    pytest.param(lambda: QUARTER.state_space(stroke_limit=(0.08, 0.01)), id="state_space"),
    pytest.param(lambda: QUARTER.state_space(stroke_limit=[0.08, 0.08]), id="equal pair"),
    pytest.param(
        lambda: s.simulate(QUARTER, None, roads.Bump(), 0.1, stroke_limit=(0.08, 0.01)),
        id="simulate",
    ),
    pytest.param(
        lambda: s.simulate_batch(
            QUARTER, None, roads.Bump(), 0.1, n_runs=2, stroke_limit=(0.08, 0.01)
        ),
        id="simulate_batch",
    ),
    pytest.param(
        lambda: synthesis.state_feedback(QUARTER, u_max=1500, stroke_limit=(0.08, 0.01)),
        id="state_feedback",
    ),
    pytest.param(
        lambda: s.models.as_state_space(QUARTER, stroke_limit=np.array([0.08, 0.01])),
        id="as_state_space",
    ),
]


@pytest.mark.parametrize("call", PAIRS)
def test_a_front_rear_pair_on_the_one_axle_quarter_car_is_refused(call):
    with pytest.raises(s.ModelError, match=r"^stroke_limit: the QuarterCar has one axle"):
        call()


def test_a_front_rear_pair_on_a_half_car_sets_each_axle():
    c2 = s.HalfCar().state_space(stroke_limit=(0.08, 0.01)).C2
    assert (c2[0, 0], c2[1, 1]) == pytest.approx((1 / 0.08, 1 / 0.01))


def kept_objects():
    """(object, attribute, the caller's array it was built from) for each kept array."""
    t = np.linspace(0.0, 1.0, 11)
    w, m, d = np.zeros(11), np.full(11, 973.0), np.full(11, 1e-3)
    t_road, t_mass, t_delay = t.copy(), t.copy(), t.copy()
    return [
        (roads.SampledRoad(t_road, w), "w", w),
        (roads.SampledRoad(t_road, w), "t", t_road),
        (s.SampledMass(t_mass, m), "values", m),
        (s.SampledMass(t_mass, m), "t", t_mass),
        (delays.Sampled(t_delay, d), "values", d),
        (delays.Sampled(t_delay, d), "t", t_delay),
    ]


@pytest.mark.parametrize("index", range(6))
def test_a_kept_array_is_a_read_only_copy(index):
    obj, name, given = kept_objects()[index]
    before = np.array(getattr(obj, name))
    given *= 2.0  # the caller changes its array afterwards
    given += 0.5
    kept = getattr(obj, name)
    assert np.array_equal(np.asarray(kept).ravel(), before.ravel()), (type(obj).__name__, name)
    assert not kept.flags.writeable
    with pytest.raises(ValueError):
        kept[0] = 1.0


def test_a_sampled_road_changed_by_its_caller_gives_the_same_signal():
    t, w = np.linspace(0.0, 1.0, 11), np.zeros(11)
    road = roads.SampledRoad(t, w)
    w[3] = 5.0
    assert road.signal([0.3], QUARTER)[0, 0] == 0.0


def test_an_output_feedback_without_acd_keeps_it_read_only():
    law = s.OutputFeedback(np.eye(2) * -1, None, np.ones((2, 4)), np.ones((1, 2)), np.eye(4))
    assert not law.Acd.flags.writeable


CLAIMED = [
    pytest.param(
        lambda: roads.SampledRoad(np.broadcast_to(0.0, (BILLION,)), np.zeros(2)),
        s.RoadError,
        "t",
        id="road times",
    ),
    pytest.param(
        lambda: roads.SampledRoad(np.arange(2.0), np.broadcast_to(0.0, (BILLION, 1))),
        s.RoadError,
        "w",
        id="road samples",
    ),
    pytest.param(
        lambda: s.SampledMass(np.broadcast_to(0.0, (BILLION,)), [1.0, 2.0]),
        s.ModelError,
        "t",
        id="mass times",
    ),
    pytest.param(
        lambda: s.SampledMass([0.0, 1.0], np.broadcast_to(973.0, (BILLION,))),
        s.ModelError,
        "values",
        id="mass values",
    ),
    pytest.param(
        lambda: delays.Sampled(None, np.broadcast_to(1e-3, (BILLION,))),
        s.DelayError,
        "values",
        id="delay values",
    ),
]


@pytest.mark.parametrize("build, error, named", CLAIMED)
def test_an_array_claiming_a_billion_samples_is_refused_before_it_is_copied(build, error, named):
    with pytest.raises(error, match=rf"^{named}: 1000000000 samples would need .* memory budget"):
        build()


HUGE_MATRICES = [
    pytest.param(
        lambda: s.StateFeedback(np.broadcast_to(0.0, (1, BILLION))),
        s.ControllerError,
        "K",
        id="gain",
    ),
    pytest.param(
        lambda: s.OutputFeedback(
            np.broadcast_to(0.0, (10**5, 10**5)),
            None,
            np.zeros((10**5, 1)),
            np.zeros((1, 10**5)),
            [[1.0, 1.0, 1.0, 0.0]],
        ),
        s.ControllerError,
        "Ac",
        id="controller",
    ),
    pytest.param(
        lambda: s.StateSpace(
            np.broadcast_to(0.0, (10**5, 10**5)),
            np.zeros((10**5, 1)),
            np.zeros((10**5, 1)),
            np.zeros((1, 10**5)),
            np.zeros((1, 1)),
            np.zeros((1, 10**5)),
        ),
        s.ModelError,
        "A",
        id="plant",
    ),
]


@pytest.mark.parametrize("build, error, named", HUGE_MATRICES)
def test_a_matrix_of_a_billion_entries_is_refused_before_it_is_copied(build, error, named):
    with pytest.raises(error, match=rf"^{named}: \d+ entries, more than the \d+ a matrix"):
        build()


def test_a_measured_road_longer_than_the_run_is_accepted():
    t = np.linspace(0.0, 2.0, 2001)
    w = 0.01 * np.sin(2 * np.pi * t)
    result = s.simulate(QUARTER, None, roads.SampledRoad(t, w), 1.0)
    assert result.duration == 1.0
    with pytest.raises(s.RoadError, match="^road samples: samples span"):
        s.simulate(QUARTER, None, roads.SampledRoad(t[:500], w[:500]), 1.0)  # ends too early


# --- the rest of the core API's list: each refused, naming its argument -------------------

REFUSED = [
    pytest.param(
        lambda: s.simulate(s.QuarterCar(), None, None, 0.1, progress="yes"),
        s.SettingsError,
        "progress",
        id="progress yes",
    ),
    pytest.param(
        lambda: s.simulate_batch(s.QuarterCar(), None, None, 0.1, n_runs=2, progress=2),
        s.SettingsError,
        "progress",
        id="progress 2",
    ),
    pytest.param(
        lambda: s.norms.hinf_norm(np.eye(2), [[1.0]], [[1.0]]), s.SettingsError, "B", id="norm B"
    ),
    pytest.param(
        lambda: s.norms.hinf_norm(-np.eye(2), [[1.0], [1.0]], [[1.0]]),
        s.SettingsError,
        "C",
        id="norm C",
    ),
    pytest.param(
        lambda: s.analysis.frequency_response(
            s.QuarterCar(), s.StateFeedback(np.zeros((1, 4))), [1.0], output=np.ones((1, 3))
        ),
        s.SettingsError,
        "output",
        id="response output",
    ),
    pytest.param(
        lambda: s.analysis.frequency_response(
            s.QuarterCar(), s.StateFeedback(np.zeros((1, 4))), [np.nan]
        ),
        s.SettingsError,
        "omega",
        id="response omega",
    ),
    pytest.param(
        lambda: s.uncertainty.sampled_plants(s.QuarterCar(), {"m_s": (900, 1000)}, 3, seed=-1),
        s.ModelError,
        "seed",
        id="samples seed",
    ),
    pytest.param(
        lambda: s.uncertainty.sampled_plants(s.QuarterCar(), {"m_s": (900, 1000)}, 10**9),
        s.ModelError,
        "count",
        id="samples count",
    ),
]


@pytest.mark.parametrize("call, error, named", REFUSED)
def test_a_bad_argument_of_the_core_api_is_refused_naming_it(call, error, named):
    with pytest.raises(error, match=rf"^{named}: "):
        call()


def test_a_numpy_integer_count_of_sampled_plants_is_accepted():
    plants = s.uncertainty.sampled_plants(s.QuarterCar(), {"m_s": (900, 1000)}, np.int64(3))
    assert len(plants) == 3


@pytest.mark.parametrize("name", ["x" * 201, "a\nb", "tab\there", ""])
def test_a_channel_name_a_design_file_could_not_hold_is_refused_by_the_plant(name):
    ss = s.QuarterCar().state_space()
    with pytest.raises(s.ModelError, match="^state_names: expected 4 non-empty printable"):
        s.StateSpace(ss.A, ss.B, ss.B1, ss.C1, ss.D1, ss.C2, state_names=(name, "b", "c", "d"))


def test_a_design_of_a_plant_with_long_printable_names_reads_back(tmp_path):
    ss = s.QuarterCar().state_space(0.1)
    names = ("x" * 200, "stroke */ tyre", "v_body", "v_wheel")
    plant = s.StateSpace(ss.A, ss.B, ss.B1, ss.C1, ss.D1, ss.C2, state_names=names)
    design = synthesis.state_feedback(plant, u_max=1500)
    assert synthesis.load_design(design.save(tmp_path / "d.json")).plant.state_names == names
