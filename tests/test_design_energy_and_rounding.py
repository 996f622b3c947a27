"""What a design certifies, in numbers a user can check a road against (``certified_energy``,
``road_energy``, ``covers``), and its law rounded for print with its own certificate
(``rounded``)."""

import numpy as np
import pytest

import suspension as s
from suspension import roads
from suspension import synthesis as syn
from suspension import thesis as T
from suspension.errors import SettingsError

QUARTER = s.QuarterCar()


@pytest.fixture(scope="module")
def design():
    return syn.state_feedback(QUARTER, u_max=1500, stroke_limit=0.08)


def test_the_certified_energy_is_rho_over_gamma_squared(design):
    assert design.certified_energy == design.settings["rho"] / design.gamma**2


def test_the_road_energy_is_the_integral_of_the_disturbance_squared(design):
    """A sampled road w(t) = a on [0, 1] s (piecewise linear, so the trapezoidal rule is
    exact) has energy a^2 over one second, and twice that over two."""
    road = roads.SampledRoad([0.0, 1.0, 2.0], [0.3, 0.3, 0.3])
    assert design.road_energy(road, duration=1.0, dt=1e-3) == pytest.approx(0.09, rel=1e-12)
    assert design.road_energy(road, duration=2.0, dt=1e-3) == pytest.approx(0.18, rel=1e-12)


def test_covers_compares_a_roads_energy_with_the_certificate(design):
    w_max = design.certified_energy
    inside = roads.SampledRoad([0.0, 1.0], [np.sqrt(0.9 * w_max)] * 2)
    outside = roads.SampledRoad([0.0, 1.0], [np.sqrt(1.1 * w_max)] * 2)
    assert design.covers(inside, duration=1.0)
    assert not design.covers(outside, duration=1.0)


def test_a_big_bump_lies_outside_what_the_certificate_covers(design):
    bump = roads.Bump(0.1, 2, 20)
    assert design.road_energy(bump, 2.0) > design.certified_energy
    assert not design.covers(bump, 2.0)


@pytest.mark.parametrize("dt", [0, -1e-3, float("nan"), 1e-12])
def test_a_bad_grid_is_refused(design, dt):
    with pytest.raises(SettingsError, match="dt"):
        design.road_energy(roads.Flat(), 1.0, dt)


def test_rounded_gains_keep_the_certificate_that_still_proves_them(design):
    """At 6 digits the design's own certificate still proves the rounded gain: the same
    theorem and gamma, the norm that of the rounded gain."""
    printed = design.rounded(6)
    K = np.asarray(printed.K)
    assert np.array_equal(K, np.array([[float(f"{x:.5e}") for x in design.K.ravel()]]))
    assert not np.array_equal(K, design.K)
    assert printed.theorem == design.theorem and printed.gamma == design.gamma
    assert printed.verified and printed.certificate.keys() == design.certificate.keys()
    assert printed.hinf_norm == s.analysis.state_feedback_hinf_norm(design.plant, K)


def test_rounded_gains_the_certificate_no_longer_proves_are_analysed_again(design):
    """At 3 digits the solver's tight certificate fails for the rounded gain: Corollary 4.1
    certifies it afresh, with its own gamma."""
    printed = design.rounded(3)
    assert printed.theorem == "Corollary 4.1" and printed.verified
    K = np.asarray(printed.K)
    assert np.array_equal(K, np.array([[float(f"{x:.2e}") for x in design.K.ravel()]]))
    assert printed.settings["u_max"] == design.settings["u_max"]
    assert printed.gamma == pytest.approx(design.gamma, rel=0.05)


def test_rounded_output_feedback_keeps_its_measurement():
    design = syn.output_feedback(QUARTER, C=[[1, 1, 1, 0]], u_max=1000, stroke_limit=0.1)
    printed = design.rounded(3)
    assert printed.theorem == "Corollary 3.1" and printed.verified
    np.testing.assert_array_equal(printed.K.C, design.K.C)
    assert printed.K.Ac[0, 0] == float(f"{design.K.Ac[0, 0]:.2e}")


@pytest.mark.parametrize("digits", [0, 18, 2.5, "3"])
def test_bad_digits_are_refused(design, digits):
    with pytest.raises(SettingsError, match="digits"):
        design.rounded(digits)


def test_every_theorem_has_an_analysis_to_round_with():
    from suspension.synthesis.design import ANALYSES, VERIFIERS

    assert set(VERIFIERS) <= set(ANALYSES)


def test_a_stiff_delayed_output_feedback_rounded_too_far_is_refused_not_misreported():
    """Theorem 3.4's law keeps its certificate at 7 digits; at 3 its own certificate fails and
    Theorem 3.3's analysis (at the solver's accuracy limit, Design.rounded's Notes) either
    refuses it or certifies it afresh, never the old gamma taken over."""
    design = syn.output_feedback(
        QUARTER, C=T.MEASUREMENT_3_77, u_max=1000, stroke_limit=0.1, delay_max=5e-3
    )
    kept = design.rounded(7)
    assert kept.theorem == "Theorem 3.4" and kept.verified and kept.gamma == design.gamma
    try:
        printed = design.rounded(3)
    except syn.SynthesisError as e:
        assert str(e).startswith("Theorem 3.3 analysis")
    else:
        assert printed.theorem == "Theorem 3.3" and printed.verified
        assert syn.Design.from_json(printed.to_json()).verified
