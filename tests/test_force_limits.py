"""Force limits wherever a user needs them: Theorem 3.2 and the fuzzy designs (Corollary 5.2,
Theorem 5.2) take an optional ``u_max``, certified by an inequality of the form of (4.31) and
verified like the others; their analyses (Theorem 3.1, Corollary/Theorem 5.1) too."""

import json

import numpy as np
import pytest

import suspension as s
from suspension import synthesis as syn
from suspension import thesis as T
from suspension.errors import SettingsError, SuspensionError

QUARTER = s.QuarterCar()
U_MAX = 3000.0
DELAYS = dict(delay_min=2e-3, delay_max=6e-3, stroke_limit=0.1)
FUZZY = dict(delay_max=0.01, mu=0.1, stroke_limit=0.1)

SYNTHESES = {
    "Theorem 3.2": lambda **kw: syn.delay_partitioned_state_feedback(QUARTER, **DELAYS, **kw),
    "Corollary 5.2": lambda **kw: syn.fuzzy_state_feedback(QUARTER, T.RANGES_5_5, **FUZZY, **kw),
    "Theorem 5.2": lambda **kw: syn.fuzzy_state_feedback(
        QUARTER, T.RANGES_5_5, fault=(0.1, 0.5), **FUZZY, **kw
    ),
}

ANALYSES = {
    "Theorem 3.2": lambda K, **kw: syn.analyze_delay_partitioned_state_feedback(
        QUARTER, K, **DELAYS, **kw
    ),
    "Corollary 5.2": lambda K, **kw: syn.analyze_fuzzy_state_feedback(
        QUARTER, K, T.RANGES_5_5, **FUZZY, **kw
    ),
    "Theorem 5.2": lambda K, **kw: syn.analyze_fuzzy_state_feedback(
        QUARTER, K, T.RANGES_5_5, fault=(0.1, 0.5), **FUZZY, **kw
    ),
}

SOLVED = {}


def limited(theorem):
    """The design of ``theorem`` with the force limit, and without, solved once."""
    if theorem not in SOLVED:
        SOLVED[theorem] = (SYNTHESES[theorem](u_max=U_MAX), SYNTHESES[theorem]())
    return SOLVED[theorem]


def gain_norm(design) -> float:
    """The largest 2-norm of the design's gains: smaller where the limit bites."""
    gains = design.K if isinstance(design.K, list) else [design.K]
    return max(float(np.linalg.norm(k)) for k in gains)


@pytest.mark.parametrize("theorem", sorted(SYNTHESES))
def test_the_limit_is_certified_and_handed_to_the_law(theorem):
    design, free = limited(theorem)
    assert design.verified and design.settings["u_max"] == U_MAX
    assert any("force" in name for name in design.verification.margins)
    assert design.controller().u_max == U_MAX
    assert free.settings["u_max"] is None
    assert not any("force" in name for name in free.verification.margins)
    assert design.gamma > free.gamma  # the limit costs performance
    assert gain_norm(design) < gain_norm(free)


@pytest.mark.parametrize("theorem", sorted(SYNTHESES))
def test_a_file_claiming_a_tighter_limit_is_refused(theorem):
    design, _ = limited(theorem)
    doc = json.loads(design.to_json())
    doc["design"]["settings"]["u_max"] = U_MAX / 10
    with pytest.raises(SuspensionError, match="force"):
        syn.Design.from_json(json.dumps(doc))


@pytest.mark.parametrize("theorem", sorted(SYNTHESES))
def test_the_analysis_certifies_the_limited_gains_and_charges_a_tighter_limit(theorem):
    """A force limit never makes an analysis infeasible (a smaller ellipsoid always keeps it)
    but costs gamma: the certified disturbance energy rho / gamma^2 shrinks."""
    design, _ = limited(theorem)
    analysis = ANALYSES[theorem](design.K, u_max=U_MAX)
    assert analysis.verified and analysis.settings["u_max"] == U_MAX
    assert analysis.gamma <= design.gamma * 1.01  # fixed gains, the P-form is no looser
    tighter = ANALYSES[theorem](design.K, u_max=U_MAX / 10)
    assert tighter.verified and tighter.gamma > 2 * analysis.gamma


@pytest.mark.parametrize("u_max", [0, -1.0, float("nan"), "x"])
def test_a_bad_limit_is_refused_before_solving(u_max):
    for synthesis in SYNTHESES.values():
        with pytest.raises(SettingsError, match="u_max"):
            synthesis(u_max=u_max)


def test_a_zero_delay_min_is_refused_with_the_designs_that_allow_it():
    with pytest.raises(SettingsError, match="delay_min.*fuzzy_state_feedback.*output_feedback"):
        syn.delay_partitioned_state_feedback(QUARTER, delay_min=0, delay_max=6e-3)


def test_a_fault_ratio_below_the_interval_is_refused():
    """M_a0 (1 +- J_a) must cover the fault interval: J_a = 0.2 certifies m_a in [0.24, 0.36]
    only, not the (0.1, 0.5) the design would claim."""
    with pytest.raises(SettingsError, match="fault_ratio"):
        syn.fuzzy_state_feedback(QUARTER, T.RANGES_5_5, fault=(0.1, 0.5), fault_ratio=0.2, **FUZZY)
