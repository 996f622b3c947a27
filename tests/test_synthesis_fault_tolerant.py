"""Theorem 4.2 (synthesis) and Theorem 4.1 (analysis): the fault-tolerant designs of Section
4.4, Tables 4.1 and 4.2, and the loop under Markov faults."""

import numpy as np
import pytest

import suspension as s
from suspension import roads
from suspension import synthesis as syn
from suspension import thesis as T

# ------------------------------------------------------------ Theorem 4.2 / 4.1, Chapter 4

FT = dict(u_max=1500, stroke_limit=0.08)


@pytest.mark.parametrize(
    "modes, thesis_gamma",
    [(T.MODES_4_35, T.GAMMA_4_35), (T.MODES_4_38, T.GAMMA_4_38)],
    ids=["faulty modes I-III", "normal, partial, outage"],
)
def test_theorem_4_2_reproduces_section_4_4(modes, thesis_gamma):
    d = syn.fault_tolerant_state_feedback(
        s.QuarterCar(), generator=T.GENERATOR_4_4, modes=modes, **FT
    )
    assert d.verified
    assert d.gamma == pytest.approx(thesis_gamma, rel=0.03)
    assert d.gamma <= thesis_gamma * 1.01
    ss = s.QuarterCar().state_space(0.08)
    for (lo, hi), K, norm in zip(modes, d.K, d.hinf_norm):
        for m_a in (lo, hi):  # every effectiveness of the mode's interval ends is stable
            assert np.max(np.linalg.eigvals(ss.A + m_a * ss.B @ K).real) < 0
        # a mode frozen forever is not the jump system gamma bounds (the outage mode is the
        # passive car), so its norm is reported, finite, not bounded by gamma
        assert np.isfinite(norm)
    if modes == T.MODES_4_38:
        assert not np.any(d.K[2])  # the outage gain never enters the loop


def test_theorem_4_1_certifies_the_printed_gains():
    a = syn.analyze_fault_tolerant_state_feedback(
        s.QuarterCar(), T.K_4_35, generator=T.GENERATOR_4_4, modes=T.MODES_4_35, **FT
    )
    assert a.verified
    assert a.gamma == pytest.approx(T.GAMMA_4_35, rel=0.01)


@pytest.mark.parametrize("k", sorted(T.TABLE_4_1))
def test_table_4_1_scaled_generator(k):
    d = syn.fault_tolerant_state_feedback(
        s.QuarterCar(), generator=k * T.GENERATOR_4_4, modes=T.MODES_4_38, **FT
    )
    assert d.verified and d.gamma == pytest.approx(T.TABLE_4_1[k], rel=0.03)


@pytest.mark.parametrize("lo", sorted(T.TABLE_4_2))
def test_table_4_2_mode_bounds(lo):
    d = syn.fault_tolerant_state_feedback(
        s.QuarterCar(), generator=T.GENERATOR_4_4, modes=((1, 1), (lo, 1), (0, 0)), **FT
    )
    assert d.verified and d.gamma == pytest.approx(T.TABLE_4_2[lo], rel=0.03)


def test_a_fault_tolerant_design_simulates_under_markov_faults():
    d = syn.fault_tolerant_state_feedback(
        s.QuarterCar(), generator=T.GENERATOR_4_4, modes=T.MODES_4_35, **FT
    )
    faults = s.MarkovFaults(T.GENERATOR_4_4, T.MODES_4_35, seed=1, effectiveness="uniform")
    res = s.simulate(s.QuarterCar(), d.controller(), roads.Bump(0.06, 5, 30), 3.0, faults=faults)
    assert res.constraints_ok().z2_ok  # |z2| <= 1
    assert res.peak("u_applied")["applied_force"] <= 1500  # the bound is on |m_a u|


def test_fault_tolerant_bad_input():
    with pytest.raises(s.SettingsError, match="^generator: off-diagonal"):
        syn.fault_tolerant_state_feedback(
            s.QuarterCar(), generator=[[-1, -1], [1, -1]], modes=[(0, 1)] * 2, **FT
        )
    with pytest.raises(s.SettingsError, match="^generator: each row"):
        syn.fault_tolerant_state_feedback(
            s.QuarterCar(), generator=[[-1, 2], [1, -1]], modes=[(0, 1)] * 2, **FT
        )
    with pytest.raises(s.SettingsError, match="^modes: mode 1"):
        syn.fault_tolerant_state_feedback(
            s.QuarterCar(), generator=T.GENERATOR_4_4, modes=[(0, 1), (0.8, 0.2), (0, 0)], **FT
        )
    with pytest.raises(s.SettingsError, match="^modes: expected 3"):
        syn.fault_tolerant_state_feedback(
            s.QuarterCar(), generator=T.GENERATOR_4_4, modes=[(0, 1)], **FT
        )
    with pytest.raises(s.SettingsError, match=r"^gains\[0\]"):
        syn.analyze_fault_tolerant_state_feedback(
            s.QuarterCar(), [np.zeros((2, 4))] * 3, generator=T.GENERATOR_4_4, modes=T.MODES_4_35
        )
