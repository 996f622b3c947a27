"""What no theorem certifies is refused before any solve: constrained outputs that read the
disturbance directly (z2 = C2 x + D2 w with D2 != 0, as the full car's tyre rows read the
road displacement). The LMIs bound |z2_q| <= 1 through the ellipsoid x^T P x <= rho that an
energy-bounded w cannot leave; D2 w has no peak bound, so a design there would certify a
loop whose constraints any short road spike breaks."""

import dataclasses

import numpy as np
import pytest

import suspension as s
from suspension import synthesis as syn
from suspension import thesis as T

FULL = s.FullCar()
MASSES = {"m_s": (1300.0, 1500.0)}  # around the full car's 1400 kg
TYRE_ROWS_READ_THE_ROAD = dataclasses.replace(
    s.QuarterCar().state_space(), D2=np.array([[0.0], [1e-3]])
)
"""A quarter car whose tyre row of z2 reads the road's velocity too."""


def _designs(plant, car) -> dict:
    """Every synthesis function on ``plant``; ``car`` is the car of those that take mass
    ranges."""
    n, m = plant.state_space().B.shape if isinstance(plant, s.Car) else plant.B.shape
    gain = np.zeros((m, n))
    faults = dict(generator=T.GENERATOR_4_4, modes=T.MODES_4_35)
    delays = dict(delay_min=1e-3, delay_max=5e-3)
    return {
        "state_feedback": lambda: syn.state_feedback(plant, u_max=1500),
        "analyze_state_feedback": lambda: syn.analyze_state_feedback(plant, gain, u_max=1500),
        "delay_partitioned": lambda: syn.delay_partitioned_state_feedback(plant, **delays),
        "delay_partitioned over a list": lambda: syn.delay_partitioned_state_feedback(
            [plant.state_space() if isinstance(plant, s.Car) else plant] * 2, **delays
        ),
        "analyze_delay_partitioned": lambda: syn.analyze_delay_partitioned_state_feedback(
            plant, gain, **delays
        ),
        "output_feedback": lambda: syn.output_feedback(plant, C=np.eye(n)[:1], u_max=1500),
        "fault_tolerant": lambda: syn.fault_tolerant_state_feedback(plant, u_max=1500, **faults),
        "analyze_fault_tolerant": lambda: syn.analyze_fault_tolerant_state_feedback(
            plant, [gain] * 3, u_max=1500, **faults
        ),
        "certified_bound_samples": lambda: syn.certified_bound_samples([plant], gain, u_max=1500),
        "fuzzy": lambda: syn.fuzzy_state_feedback(car, MASSES, delay_max=0.01, mu=0.1),
        "sliding_mode": lambda: syn.sliding_mode_design(car, MASSES),
        "delay_partitioned over mass ranges": lambda: syn.delay_partitioned_state_feedback(
            car, mass_ranges=MASSES, **delays
        ),
    }


CASES = [("full car", name) for name in _designs(FULL, FULL)] + [
    ("a StateSpace with D2", name)
    for name in _designs(TYRE_ROWS_READ_THE_ROAD, FULL)
    if name not in ("fuzzy", "sliding_mode", "delay_partitioned over mass ranges")
]


@pytest.mark.parametrize(("plant", "name"), CASES)
def test_a_plant_whose_constraints_read_the_road_is_refused_before_solving(plant, name):
    plant = FULL if plant == "full car" else TYRE_ROWS_READ_THE_ROAD
    with pytest.raises(s.SettingsError, match=r"^(plant|model)(\[0\])?: .*D2 != 0"):
        _designs(plant, FULL)[name]()


def test_the_full_car_still_simulates():
    res = s.simulate(FULL, s.Passive(), s.roads.Bump(), 1.0)
    assert np.isfinite(res.rms()["heave_acceleration"])


def _design_on(plant) -> syn.Design:
    """A Design carrying ``plant`` and a verification that claims every inequality holds,
    assembled by hand as a user could, without any solve."""
    first = plant[0] if isinstance(plant, list) else plant
    n, m = first.B.shape if isinstance(first, s.StateSpace) else first.state_space().B.shape
    return syn.Design(
        theorem="Corollary 4.2",
        K=np.zeros((m, n)),
        gamma=1.0,
        plant=plant,
        status="optimal",
        settings={"u_max": 1500.0, "rho": 1.0, "stroke_limit": None, "tyre_rows": None},
        certificate={"P": np.eye(n), "Pbar": np.eye(n), "g": 1.0},
        verification=syn.Verification({"claimed": -1.0}),
    )


QUARTER_SS = s.QuarterCar().state_space()


@pytest.mark.parametrize(
    ("plant", "where"),
    [
        (FULL, "plant"),
        (TYRE_ROWS_READ_THE_ROAD, "plant"),
        ([QUARTER_SS, TYRE_ROWS_READ_THE_ROAD], r"plant\[1\]"),
    ],
    ids=["full car", "a StateSpace with D2", "a vertex list with D2 at one vertex"],
)
def test_a_design_cannot_be_built_on_a_plant_whose_constraints_read_the_road(
    plant, where, nothing_computed
):
    """No Design claiming verified=True exists for such a plant, however it is assembled
    (falsify, export_c and simulate would otherwise take it at its word)."""
    with pytest.raises(s.SettingsError, match=rf"^{where}: .*D2 != 0"):
        _design_on(plant)


def test_a_design_cannot_be_moved_onto_a_plant_whose_constraints_read_the_road():
    design = _design_on(QUARTER_SS)
    assert design.verified  # the claim a hand-built design makes for itself
    with pytest.raises(s.SettingsError, match=r"^plant: .*D2 != 0"):
        dataclasses.replace(design, plant=TYRE_ROWS_READ_THE_ROAD)


@pytest.mark.parametrize(
    "plant", [FULL, TYRE_ROWS_READ_THE_ROAD], ids=["full car", "a StateSpace with D2"]
)
def test_a_design_file_whose_plant_reads_the_road_is_refused(plant):
    """A hand-written file: a quarter car's design with its plant replaced."""
    import json

    from suspension.synthesis import design_file

    document = json.loads(syn.state_feedback(s.QuarterCar(), u_max=1500).to_json())
    document["design"]["plant"] = design_file.encode(plant)
    with pytest.raises(s.DesignFileError, match=r"plant: .*D2 != 0") as caught:
        syn.Design.from_json(json.dumps(document))
    assert caught.value.field == "plant"


@pytest.mark.parametrize(
    "design",
    [
        lambda r: syn.fuzzy_state_feedback(s.QuarterCar(), r, delay_max=0.01, mu=0.1),
        lambda r: syn.sliding_mode_design(s.HalfCar(), r),
        lambda r: syn.delay_partitioned_state_feedback(
            s.QuarterCar(), delay_min=1e-3, delay_max=5e-3, mass_ranges=r
        ),
    ],
    ids=["fuzzy", "sliding mode", "delay partitioned"],
)
def test_mass_ranges_that_leave_out_the_car_it_runs_on_are_refused_before_solving(design):
    """The design runs on its car (design.simulate): ranges certifying other masses only
    would certify a loop that never runs."""
    with pytest.raises(s.SettingsError, match=r"^mass_ranges: m_s's range \[2000, 2100\] kg"):
        design({"m_s": (2000.0, 2100.0)})
