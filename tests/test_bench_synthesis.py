"""The synthesis benchmark (``python -m suspension.bench_synthesis``) times the designs the
report computes: each design function is called with the settings its chapter passes
(recorded here instead of solved)."""

from __future__ import annotations

import types

import pytest

from suspension import bench_synthesis as bench
from suspension import thesis as T
from suspension.experiments import chapter3, chapter4, chapter5, chapter6

DESIGNS = (
    "analyze_fuzzy_state_feedback",
    "delay_partitioned_state_feedback",
    "fault_tolerant_state_feedback",
    "fuzzy_state_feedback",
    "output_feedback",
    "sliding_mode_design",
    "state_feedback",
)


@pytest.fixture
def calls(monkeypatch):
    """Every design call of one quick run of the bench, (function name, keyword arguments),
    each answered by a design of gamma 1 that took no time."""
    made = []

    def recorder(name):
        def design(*args, **kwargs):
            made.append((name, kwargs))
            return types.SimpleNamespace(gamma=1.0, compile_time=0.0, solve_time=0.0, verified=True)

        return design

    for name in DESIGNS:
        monkeypatch.setattr(bench, name, recorder(name))
    monkeypatch.setattr(bench, "sdpa_installed", lambda: False)
    monkeypatch.setattr(bench, "_sampled_analysis", lambda quick: None)
    assert bench.main(["--quick"]) == 0
    return made


def _of(calls, name):
    return [kwargs for called, kwargs in calls if called == name]


def test_theorem_3_2_takes_section_3_2s_settings(calls):
    (m1,) = _of(calls, "delay_partitioned_state_feedback")
    assert m1 == {**chapter3.DP, "partitions": 1, "solver": "clarabel"}


def test_output_feedback_takes_section_3_3s_settings(calls):
    first, *table = _of(calls, "output_feedback")
    assert first == chapter3.OF
    assert [kw.pop("delay_max") for kw in table] == list(T.TABLE_3_1)
    assert all(kw == chapter3.OF_DELAYED for kw in table)


def test_chapter_4_takes_its_limits(calls):
    assert _of(calls, "state_feedback") == [chapter4.LIMITS]
    jumps = _of(calls, "fault_tolerant_state_feedback")
    assert len(jumps) == 2 + len(T.TABLE_4_1) + len(T.TABLE_4_2)
    for kw in jumps:
        assert {k: kw[k] for k in chapter4.LIMITS} == chapter4.LIMITS


def test_chapter_5_takes_its_design_settings(calls):
    fuzzy = _of(calls, "fuzzy_state_feedback") + _of(calls, "analyze_fuzzy_state_feedback")
    assert len(fuzzy) == 3
    for kw in fuzzy:
        assert {k: kw[k] for k in chapter5.DESIGN} == chapter5.DESIGN
    assert [kw.get("fault") for kw in fuzzy] == [None, chapter5.FAULT, chapter5.FAULT]


def test_theorem_6_1_takes_the_reports_stroke_limit(calls):
    assert _of(calls, "sliding_mode_design") == [chapter6.PRINTED_ROWS]
    assert chapter6.PRINTED_ROWS["stroke_limit"] == chapter6.Z_MAX
