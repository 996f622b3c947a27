"""Theorem 6.1: the sliding-surface gains of Section 6.4, their analysis, and the surface
checks."""

import numpy as np
import pytest

import suspension as s
from suspension import synthesis as syn
from suspension import thesis as T

# ---------------------------------------------------------------- Theorem 6.1, Chapter 6


@pytest.fixture(scope="module")
def theorem_6_1():
    return syn.sliding_mode_design(
        s.HalfCar(), T.RANGES_6_4, G=-T.SURFACE_6_18, stroke_limit=0.1, tyre_rows="printed"
    )


def test_theorem_6_1_reproduces_section_6_4(theorem_6_1):
    """With the printed tyre rows of (2.17), as the thesis computed it (thesis 5.8483)."""
    d = theorem_6_1
    assert d.verified and len(d.K) == 8
    assert d.gamma == pytest.approx(T.GAMMA_6_4, rel=0.03)
    assert d.gamma <= T.GAMMA_6_4 * 1.01
    for ss, K, norm in zip(syn_vertices(), d.K, d.hinf_norm):
        assert np.max(np.linalg.eigvals(ss.A + ss.B @ K).real) < 0
        assert norm <= d.gamma


def test_theorem_6_1_design_hands_the_sliding_law_to_the_simulator(theorem_6_1):
    ctrl = theorem_6_1.controller(lambda_=0.5, eta=0.1)
    assert isinstance(ctrl, s.SlidingMode) and len(ctrl.gains) == 8
    np.testing.assert_array_equal(ctrl.G, -T.SURFACE_6_18)  # the sign that reaches s = 0


def test_a_users_half_car_gets_a_surface_of_its_own():
    """The default surface is computed from the car's vertices, never the thesis's printed
    (6.18): it meets (6.18)'s conditions and the reaching condition's sign (G B_i with
    eigenvalues of positive real part) on a half car of other masses and geometry."""
    from suspension.uncertainty import fuzzy_model

    car = s.HalfCar(m_s=1100.0, I_phi=1500.0, m_uf=55.0, m_ur=60.0, l1=1.1, l2=1.6)
    ranges = {"m_s": (990.0, 1210.0), "m_uf": (54.0, 56.0), "m_ur": (59.0, 61.0)}
    design = syn.sliding_mode_design(car, ranges, stroke_limit=0.1)
    G = design.certificate["G"]
    assert not np.allclose(np.abs(G), np.abs(T.SURFACE_6_18))
    plants = fuzzy_model(car, ranges, stroke_limit=0.1)
    syn.check_surface(G, plants)
    for ss in plants:
        assert np.min(np.linalg.eigvals(G @ ss.B).real) > 0
    np.testing.assert_array_equal(design.controller().G, G)


def syn_vertices():
    from suspension.uncertainty import fuzzy_model

    return fuzzy_model(s.HalfCar(), T.RANGES_6_4, stroke_limit=0.1, tyre_rows="printed")


def test_surface_checks():
    plants = syn_vertices()
    syn.check_surface(T.SURFACE_6_18, plants)
    with pytest.raises(s.SettingsError, match="^G: G B1_1"):
        syn.check_surface(np.eye(2, 8, k=2), plants)
    with pytest.raises(s.SettingsError, match="^G: G B_1 is singular"):
        syn.check_surface(np.zeros((2, 8)), plants)


def test_uncertainty_vertices():
    from suspension.uncertainty import fuzzy_vertices, polytope_vertices

    corners = polytope_vertices(s.HalfCar(), {"m_uf": (36, 44), "m_ur": (40.5, 49.5)})
    assert [(v.params["m_uf"], v.params["m_ur"]) for v in corners] == [
        (36, 40.5),
        (36, 49.5),
        (44, 40.5),
        (44, 49.5),
    ]
    rules = fuzzy_vertices(s.QuarterCar(), T.RANGES_5_5)
    assert [(v.params["m_s"], v.params["m_u"]) for v in rules] == [
        (873, 104),
        (873, 124),
        (1073, 104),
        (1073, 124),
    ]  # Table 5.1
    with pytest.raises(s.ModelError, match="^mass_ranges"):
        polytope_vertices(s.HalfCar(), {"m_x": (1, 2)})


def test_theorem_6_1_analysis_certifies_the_printed_gains(theorem_6_1):
    a = syn.analyze_sliding_mode_design(
        s.HalfCar(), T.K_6_4, T.RANGES_6_4, stroke_limit=0.1, tyre_rows="printed"
    )
    assert a.verified
    assert a.gamma >= theorem_6_1.gamma * (1 - 1e-4)  # the synthesis optimum is a lower bound
    assert a.gamma == pytest.approx(T.GAMMA_6_4, rel=0.03)
    # (our own design's gains, of order 1e9 at the unattained infimum, are beyond the solver)
