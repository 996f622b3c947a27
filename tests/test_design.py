"""A Design carries what it was solved for: ``design.controller()`` is the certified law (its
force limit included) and ``design.simulate(...)`` runs the certified loop (its plant, its
constraint normalisation, a certified delay and fault process) without the user repeating a
setting."""

import json

import numpy as np
import pytest

import suspension as s
from suspension import roads
from suspension import synthesis as syn
from suspension import thesis as T

Z_MAX = 0.1  # not the default 0.08: a run normalised by the default would show it
U_MAX = 1000.0
BIG_BUMP = roads.Bump(0.1, 2, 20)
QUARTER = s.QuarterCar()

LIMITS = dict(u_max=U_MAX, stroke_limit=Z_MAX)
OF_SETTINGS = dict(C=T.MEASUREMENT_3_77, **LIMITS)
FUZZY_SETTINGS = dict(delay_max=0.01, mu=0.1, stroke_limit=Z_MAX)
FAULTS = dict(generator=T.GENERATOR_4_4, modes=T.MODES_4_35)
DELAYS = dict(delay_min=2e-3, delay_max=6e-3, stroke_limit=Z_MAX)

DESIGNS = {
    "Corollary 4.2": lambda: syn.state_feedback(QUARTER, u_max=U_MAX, stroke_limit=Z_MAX),
    "Corollary 4.1": lambda: syn.analyze_state_feedback(
        QUARTER, T.K_4_33, u_max=1500, stroke_limit=Z_MAX
    ),
    "Theorem 3.2": lambda: syn.delay_partitioned_state_feedback(QUARTER, **DELAYS),
    "Theorem 3.1": lambda: syn.analyze_delay_partitioned_state_feedback(
        QUARTER, T.K_4_33, **DELAYS
    ),
    "Corollary 3.2": lambda: syn.output_feedback(QUARTER, **OF_SETTINGS),
    "Theorem 3.4": lambda: syn.output_feedback(QUARTER, delay_max=5e-3, **OF_SETTINGS),
    "Corollary 3.1": lambda: syn.analyze_output_feedback(
        QUARTER, syn.output_feedback(QUARTER, **OF_SETTINGS).K, **LIMITS
    ),
    "Theorem 4.2": lambda: syn.fault_tolerant_state_feedback(
        QUARTER, u_max=U_MAX, stroke_limit=Z_MAX, **FAULTS
    ),
    "Theorem 4.1": lambda: syn.analyze_fault_tolerant_state_feedback(
        QUARTER, T.K_4_35, u_max=1500, stroke_limit=Z_MAX, **FAULTS
    ),
    "Corollary 5.2": lambda: syn.fuzzy_state_feedback(QUARTER, T.RANGES_5_5, **FUZZY_SETTINGS),
    "Theorem 5.2": lambda: syn.fuzzy_state_feedback(
        QUARTER, T.RANGES_5_5, fault=(0.1, 0.5), **FUZZY_SETTINGS
    ),
    "Corollary 5.1": lambda: syn.analyze_fuzzy_state_feedback(
        QUARTER, T.K_5_29, T.RANGES_5_5, **FUZZY_SETTINGS
    ),
    "Theorem 6.1": lambda: syn.sliding_mode_design(
        s.HalfCar(), T.RANGES_6_4, stroke_limit=Z_MAX, tyre_rows="printed"
    ),
}

LAWS = {
    "Corollary 4.2": s.StateFeedback,
    "Corollary 4.1": s.StateFeedback,
    "Theorem 3.2": s.StateFeedback,
    "Theorem 3.1": s.StateFeedback,
    "Corollary 3.2": s.OutputFeedback,
    "Theorem 3.4": s.OutputFeedback,
    "Corollary 3.1": s.OutputFeedback,
    "Theorem 4.2": s.ModeFeedback,
    "Theorem 4.1": s.ModeFeedback,
    "Corollary 5.2": s.FuzzyStateFeedback,
    "Theorem 5.2": s.FuzzyStateFeedback,
    "Corollary 5.1": s.FuzzyStateFeedback,
    "Theorem 6.1": s.SlidingMode,
}


SOLVED = {}


def solved(theorem):
    """Each design solved once for the module."""
    if theorem not in SOLVED:
        SOLVED[theorem] = DESIGNS[theorem]()
    return SOLVED[theorem]


@pytest.fixture(params=list(DESIGNS))
def design(request):
    d = solved(request.param)
    assert d.theorem == request.param and d.verified
    return d


MODES = ("Theorem 4.1", "Theorem 4.2")
"""The designs whose certificate bounds the applied force m_a u, not the command ((4.28))."""


def command_limit(design):
    """The law's own clip: none for the designs that bound the applied force."""
    return None if design.theorem in MODES else design.settings["u_max"]


def test_the_controller_is_the_certified_law(design):
    law = design.controller()
    assert type(law) is LAWS[design.theorem]
    assert law.u_max == command_limit(design)
    assert design.actuator_limit() == (
        design.settings["u_max"] if design.theorem in MODES else None
    )
    assert design.controller(u_max=None).u_max is None
    assert design.controller(u_max=500).u_max == 500.0


def test_simulate_runs_the_certified_loop_without_repeating_a_setting(design):
    """The run is the one the user would build by hand from every setting of the design."""
    res = design.simulate(BIG_BUMP, 0.6)
    plant, law = design.plant, LAWS[design.theorem](*_law_arguments(design))
    # as many RK4 steps per output step as the loop's fastest pole needs (the output-feedback
    # designs' near -5e4 rad/s, the sliding-mode gains' near -1e6 rad/s)
    by_hand = dict(
        substeps=s.analysis.stable_substeps(plant, law, 1e-3),
        tyre_rows=design.settings["tyre_rows"],
        delay=design.settings.get("delay_max"),
        faults=design.certified_faults(),
        force_limit=design.actuator_limit(),
    )
    ref = s.simulate(plant, law, BIG_BUMP, 0.6, stroke_limit=Z_MAX, **by_hand)
    assert res.rms() == ref.rms() and res.peak() == ref.peak()
    # the stroke normalisation is the design's: the default limit gives a larger ratio
    default = s.simulate(plant, law, BIG_BUMP, 0.6, **by_hand)
    stroke = [n for n in res.names["z2"] if "stroke" in n][0]
    assert default.peak()[stroke] == pytest.approx(res.peak()[stroke] * Z_MAX / 0.08, rel=1e-12)
    # the force limit is the design's: the big bump drives the law (or, for the designs that
    # bound the applied force, the actuator) into it
    if design.theorem in MODES:  # the actuator saturates the applied force, where it must
        assert max(res.peak("u_applied").values()) <= design.settings["u_max"]
        assert res.constraints_ok().force_bound == (design.settings["u_max"],)
    elif design.settings["u_max"] is not None:
        assert max(res.peak("u").values()) == design.settings["u_max"]
    # the delay is inside the certified range: no force reaches the plant before it
    delay = design.settings.get("delay_max")
    if delay is not None:
        early = res.t < delay - 1e-12
        assert np.all(res.u_applied[early] == 0) and np.any(res.u_applied[~early] != 0)


def _law_arguments(design):
    """The law's arguments, written out from the design's fields and settings."""
    limit = command_limit(design)
    if design.theorem.startswith(("Corollary 5", "Theorem 5")):
        return design.K, design.settings["mass_ranges"], None, False, limit
    if design.theorem == "Theorem 6.1":
        return (design.K, design.settings["mass_ranges"], design.certificate["G"])
    if isinstance(design.K, s.OutputFeedback):
        k = design.K
        return k.Ac, k.Acd, k.Bc, k.Cc, k.C, limit
    return design.K, limit


def test_a_fault_tolerant_loop_applies_its_full_force_in_a_weak_mode():
    """Theorem 4.2 certifies |m_a u| <= u_max: in a mode of 20-80 % effectiveness the actuator
    may apply the whole u_max (its command not clipped at u_max, which would cap the applied
    force at m_a u_max), and never more."""
    design = solved("Theorem 4.2")
    weak = s.MarkovFaults.fixed(0.2, 0.8)  # mode 2's interval, held, at its low end
    law = s.StateFeedback(design.K[1])  # mode 2's gain
    res = design.simulate(roads.Bump(0.1, 2, 20), 1.0, controller=law, faults=weak)
    applied, commanded = res.peak("u_applied"), res.peak("u")
    assert 0.2 * U_MAX < max(applied.values()) <= U_MAX  # a clipped command gave 0.2 u_max
    assert max(commanded.values()) > U_MAX


def test_the_design_records_every_setting():
    d = solved("Corollary 5.2")
    for key, value in FUZZY_SETTINGS.items():
        assert d.settings[key] == value
    assert d.settings["mass_ranges"] == T.RANGES_5_5
    assert d.settings["tyre_rows"] == "physical"  # the default, resolved
    assert d.plant is QUARTER
    sf = syn.state_feedback(QUARTER, u_max=U_MAX)  # no stroke limit given
    assert sf.settings["stroke_limit"] == s.models.STROKE_LIMIT
    assert sf.settings["solver"] == "clarabel" and sf.settings["margin"] == syn.MARGIN


def test_simulate_takes_overrides_and_refuses_what_it_cannot_know():
    d = syn.state_feedback(QUARTER, u_max=U_MAX, stroke_limit=Z_MAX)
    unclipped = d.simulate(BIG_BUMP, 0.6, controller=d.controller(u_max=None))
    assert max(unclipped.peak("u").values()) > U_MAX
    # a car with varying masses under the design's law, normalised by the design's limit
    varying = s.QuarterCar(m_s=s.SinusoidalMass(973, 50))
    res = d.simulate(BIG_BUMP, 0.6, plant=varying)
    ref = s.simulate(varying, d.controller(), BIG_BUMP, 0.6, stroke_limit=Z_MAX)
    assert res.rms() == ref.rms()
    vertices = s.uncertainty.polytope(s.HalfCar(), {"m_uf": (36, 44)})
    polytope = syn.delay_partitioned_state_feedback(vertices, delay_min=1e-3, delay_max=3e-3)
    with pytest.raises(s.SettingsError, match="^plant: this design was solved over a list"):
        polytope.simulate(BIG_BUMP, 0.5)
    assert polytope.simulate(BIG_BUMP, 0.5, plant=vertices[1]).constraints_ok()
    with pytest.raises(s.SettingsError, match="^law_options"):
        d.controller(eta=0.1)


def test_a_state_space_design_simulates_its_own_normalisation():
    ss = QUARTER.state_space(stroke_limit=Z_MAX)
    d = syn.state_feedback(ss, u_max=U_MAX)
    assert d.settings["stroke_limit"] is None  # the StateSpace's author normalised it
    by_car = syn.state_feedback(QUARTER, u_max=U_MAX, stroke_limit=Z_MAX)
    assert d.gamma == pytest.approx(by_car.gamma, rel=1e-9)
    a, b = d.simulate(BIG_BUMP, 0.6), by_car.simulate(BIG_BUMP, 0.6)
    assert a.peak()["stroke_ratio"] == pytest.approx(b.peak()["stroke_ratio"], rel=1e-6)


def test_every_design_round_trips_through_a_file_equal_and_verified(design, tmp_path):
    path = design.save(tmp_path / "design.json")
    loaded = syn.load_design(path)
    assert loaded == design and loaded.verified
    assert loaded.verification.margins == design.verification.margins
    assert json.loads(path.read_text())["library_version"] == s.__version__


def test_an_altered_design_file_does_not_load(tmp_path):
    d = solved("Corollary 4.2")
    path = d.save(tmp_path / "d.json")
    document = json.loads(path.read_text())
    document["design"]["gamma"] = d.gamma / 2  # a bound the certificate does not support
    document["design"]["certificate"]["g"] = (d.gamma / 2) ** 2
    path.write_text(json.dumps(document))
    with pytest.raises(s.errors.DesignFileError, match="rebuilt inequalities fail") as e:
        syn.load_design(path)
    assert e.value.field == "certificate"
    with pytest.raises(s.errors.DesignFileError, match="not a design file"):
        (tmp_path / "x.json").write_text("{}")
        syn.load_design(tmp_path / "x.json")
    with pytest.raises(s.errors.DesignFileError, match="^path: cannot read"):
        syn.load_design(tmp_path / "missing.json")
    document["format_version"] = 99
    path.write_text(json.dumps(document))
    with pytest.raises(s.errors.DesignFileError, match="format version 99"):
        syn.load_design(path)
