"""Theorem 3.2 (synthesis) and Theorem 3.1 (analysis): the delay-partitioned designs of
Section 3.2."""

import dataclasses

import numpy as np
import pytest

import suspension as s
from suspension import roads
from suspension import synthesis as syn
from suspension import thesis as T
from suspension.synthesis import lmi

# ------------------------------------------------------ Theorem 3.2 / 3.1, Chapter 3.2

DP = dict(delay_min=1e-3, delay_max=5e-3, tyre_rows="printed")


@pytest.fixture(scope="module")
def theorem_3_2():
    return syn.delay_partitioned_state_feedback(s.HalfCar(), partitions=1, **DP)


def test_theorem_3_2_reproduces_section_3_2(theorem_3_2):
    d = theorem_3_2
    # thesis 7.1277 with m = 1, computed with the printed k_s tyre rows (docs/reproduction.md)
    assert d.gamma == pytest.approx(T.GAMMA_3_2["m1"], rel=0.03)
    assert d.gamma <= T.GAMMA_3_2["m1"] * 1.01
    assert d.verified and d.K.shape == (2, 8)
    ss = s.HalfCar().state_space(0.08, tyre_rows="printed")
    assert np.max(np.linalg.eigvals(ss.A + ss.B @ d.K).real) < 0
    assert max(d.hinf_norm) <= d.gamma
    # the exact delayed response at the delay range's ends stays below the bound
    assert set(d.delayed_hinf_norm) == {1e-3, 5e-3}
    assert max(max(v) for v in d.delayed_hinf_norm.values()) <= d.gamma
    # the rebuilt inequalities are the thesis's (3.29)-(3.31), X_j column included
    assert {"(3.29) i=1", "(3.30) i=1", "(3.31) vertex 1 constraint 4"} <= set(
        d.verification.margins
    )
    assert d.certificate["X"][0].shape == (4 * 8 + 2, 8)


def test_theorem_3_2_design_holds_its_limits_under_the_section_3_2_delay(theorem_3_2):
    """d(t) = 1 + 4 |sin t| ms on the bump (3.41): stable, strokes and tyre loads within 1."""
    t = np.linspace(0, 3, 3001)
    delay = s.delays.Sampled(t, 1e-3 + 4e-3 * np.abs(np.sin(t)))
    bump = roads.Bump(height=0.1, length=2.0, speed_kmh=10.0)
    res = s.simulate(
        s.HalfCar(), theorem_3_2.controller(), bump, 3.0, dt=1e-4, delay=delay, tyre_rows="printed"
    )
    passive = s.simulate(s.HalfCar(), s.Passive(), bump, 3.0, dt=1e-4, tyre_rows="printed")
    assert res.constraints_ok()
    assert res.peak()["heave_acceleration"] < passive.peak()["heave_acceleration"]


def test_theorem_3_1_certifies_the_design_and_a_quarter_car(theorem_3_2):
    a = syn.analyze_delay_partitioned_state_feedback(s.HalfCar(), theorem_3_2.K, **DP)
    assert a.verified
    assert a.gamma <= theorem_3_2.gamma * (1 + 1e-3)  # analysis needs no S - 2P bound
    # another parameter set: the quarter car with m = 2 and a 2-6 ms delay range
    d = syn.delay_partitioned_state_feedback(
        s.QuarterCar(), delay_min=2e-3, delay_max=6e-3, partitions=2, stroke_limit=0.08
    )
    assert d.verified and d.hinf_norm[0] <= d.gamma
    longer = syn.delay_partitioned_state_feedback(
        s.QuarterCar(), delay_min=2e-3, delay_max=15e-3, partitions=2, stroke_limit=0.08
    )
    assert longer.gamma > d.gamma  # a longer delay costs performance


def test_the_reciprocally_convex_form_reaches_the_free_weighting_optimum():
    """One set of free matrices is solved in the reciprocally convex form (exact on one plant,
    docs/reproduction.md); the thesis's form with its free matrices Y_j, M_j (what
    vertex_free_matrices=True poses on one plant) reaches the same gamma."""
    args = dict(delay_min=2e-3, delay_max=6e-3, partitions=2, stroke_limit=0.08)
    rcc = syn.delay_partitioned_state_feedback(s.QuarterCar(), solver="clarabel", **args)
    fwm = syn.delay_partitioned_state_feedback(
        s.QuarterCar(), solver="clarabel", vertex_free_matrices=True, **args
    )
    assert rcc.verified and fwm.verified
    assert rcc.gamma == pytest.approx(fwm.gamma, rel=2e-4)


def test_a_numerical_error_under_the_chosen_options_is_retried_with_the_defaults(monkeypatch):
    """Clarabel's options for Theorem 3.2 were chosen on the thesis's cars: when a solve stops
    with a numerical error under them, the same problem is solved with the defaults."""
    from suspension.synthesis import delay_partitioned as dp

    calls = []
    real = dp.solve

    def solve(problem, what, solver, **options):
        calls.append(options)
        if options:
            raise s.synthesis.SynthesisError("numerical trouble", status="solver_error")
        return real(problem, what, solver, **options)

    monkeypatch.setattr(dp, "solve", solve)
    d = syn.delay_partitioned_state_feedback(
        s.QuarterCar(), delay_min=2e-3, delay_max=6e-3, stroke_limit=0.08, solver="clarabel"
    )
    assert d.verified
    assert calls == [{"chordal_decomposition_merge_method": "parent_child"}, {}]


def test_theorem_3_2_infeasible_request_raises():
    ss = s.QuarterCar().state_space(0.08)
    unstable = dataclasses.replace(ss, A=ss.A + 5.0 * np.eye(4), B=np.zeros((4, 1)))
    with pytest.raises(s.synthesis.SynthesisError):
        syn.delay_partitioned_state_feedback(unstable, delay_min=1e-3, delay_max=5e-3)


@pytest.mark.skipif(not lmi.sdpa_installed(), reason="the sdpa extra is not installed")
def test_theorem_3_2_sdpa_and_clarabel_agree():
    """The two solvers of the delay designs reach the same gamma, each point verified."""
    args = dict(delay_min=2e-3, delay_max=6e-3, partitions=2, stroke_limit=0.08)
    by = {
        name: syn.delay_partitioned_state_feedback(s.QuarterCar(), solver=name, **args)
        for name in ("sdpa", "clarabel")
    }
    assert all(d.verified and d.settings["solver"] == n for n, d in by.items())
    assert by["sdpa"].gamma == pytest.approx(by["clarabel"].gamma, rel=1e-3)
    # SDPA calls this analysis infeasible (docs/performance.md): 'auto' falls back to Clarabel
    a = syn.analyze_delay_partitioned_state_feedback(
        s.QuarterCar(), by["clarabel"].K, solver="auto", **args
    )
    assert a.verified and a.gamma <= by["clarabel"].gamma * (1 + 1e-3)


def test_solver_auto_falls_back_to_clarabel(monkeypatch):
    monkeypatch.setattr(lmi, "sdpa_installed", lambda: True)
    tried = []

    def design(name):
        tried.append(name)
        if name == "sdpa":
            raise s.synthesis.SynthesisError("numerical trouble", status="solver_error")
        return name

    assert lmi.with_solver_fallback(design, "auto") == "clarabel" and tried == ["sdpa", "clarabel"]
    with pytest.raises(s.synthesis.SynthesisError):  # a named solver is not replaced
        lmi.with_solver_fallback(design, "sdpa")
    monkeypatch.setattr(lmi, "sdpa_installed", lambda: False)
    assert lmi.solver_choice("auto") == "clarabel"
    with pytest.raises(s.SettingsError, match="^solver: 'sdpa' needs the sdpa-python"):
        lmi.solver_choice("sdpa")
    with pytest.raises(s.SettingsError, match="^solver: expected one of"):
        syn.delay_partitioned_state_feedback(
            s.QuarterCar(), delay_min=1e-3, delay_max=5e-3, solver="mosek"
        )


def test_delay_partitioned_bad_input():
    with pytest.raises(s.SettingsError, match="^delay_min, delay_max"):
        syn.delay_partitioned_state_feedback(s.QuarterCar(), delay_min=5e-3, delay_max=1e-3)
    with pytest.raises(s.SettingsError, match="^plant: expected at least one vertex"):
        syn.delay_partitioned_state_feedback([], delay_min=1e-3, delay_max=5e-3)
    with pytest.raises(s.SettingsError, match="^partitions"):
        syn.delay_partitioned_state_feedback(
            s.QuarterCar(), delay_min=1e-3, delay_max=5e-3, partitions=0
        )
    with pytest.raises(s.SettingsError, match="^delay_min"):
        syn.delay_partitioned_state_feedback(s.QuarterCar(), delay_min=np.nan, delay_max=5e-3)
    with pytest.raises(s.SettingsError, match=r"^K: expected shape \(2, 8\)"):
        syn.analyze_delay_partitioned_state_feedback(
            s.HalfCar(), np.zeros((1, 4)), delay_min=1e-3, delay_max=5e-3
        )
