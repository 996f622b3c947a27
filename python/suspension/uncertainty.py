"""Mass uncertainty as polytopes of vertex systems and as T-S fuzzy sector models.

A polytope takes every combination of the ends of the mass intervals (Section 3.2.3: m_uf in
40 +- 4 kg, m_ur in 45 +- 4.5 kg gives four vertices). A T-S sector model (Chapters 5, 6) has
one local model per fuzzy rule, at the rule's vertex of the premise ranges (membership 0: the
smallest mass, 1: the largest), in the order of Table 5.1 or 6.1.
"""

from __future__ import annotations

import itertools

import numpy as np

from .controllers import _rule_base
from .errors import ModelError
from .models import StateSpace, _Vehicle


def _vertex_model(model: _Vehicle, masses: dict) -> _Vehicle:
    params = model.params
    params.update(masses)
    return type(model)(**params)


def _intervals(model: _Vehicle, intervals: dict) -> list[tuple[str, float, float]]:
    if not isinstance(intervals, dict) or not intervals:
        raise ModelError("intervals: expected a dict of mass intervals, e.g. {'m_uf': (36, 44)}")
    out = []
    for name, rng in intervals.items():
        if name not in model._mass_names:
            raise ModelError(f"intervals: {name!r} is not a mass of {type(model).__name__}")
        try:
            lo, hi = (float(v) for v in rng)
        except (TypeError, ValueError) as e:
            raise ModelError(f"intervals[{name!r}]: expected (min, max), got {rng!r}") from e
        if not (0 < lo <= hi):
            raise ModelError(f"intervals[{name!r}]: expected 0 < min <= max, got ({lo}, {hi})")
        out.append((name, lo, hi))
    return out


def polytope_vertices(model: _Vehicle, intervals: dict) -> list[_Vehicle]:
    """The 2^k vertex models of the mass intervals (each combination of interval ends)."""
    ranges = _intervals(model, intervals)
    return [
        _vertex_model(model, {name: (lo, hi)[which] for (name, lo, hi), which in zip(ranges, ends)})
        for ends in itertools.product((0, 1), repeat=len(ranges))
    ]


def polytope(model: _Vehicle, intervals: dict, stroke_limit=0.08, tyre_rows="physical"):
    """The vertex StateSpaces of the polytope of mass intervals."""
    return [
        v.state_space(stroke_limit, tyre_rows=tyre_rows)
        for v in polytope_vertices(model, intervals)
    ]


def fuzzy_vertices(model: _Vehicle, ranges: dict, rules=None) -> list[_Vehicle]:
    """One local model per T-S rule, at the rule's vertex of the premise ranges."""
    spec = _rule_base(ranges, rules, False, model)
    names = model._mass_names
    return [
        _vertex_model(
            model,
            {
                names[index]: (lo, hi)[which]
                for (index, lo, hi), which in zip(spec["premises"], rule)
            },
        )
        for rule in spec["rules"]
    ]


def fuzzy_model(
    model: _Vehicle, ranges: dict, rules=None, stroke_limit=0.08, tyre_rows="physical"
) -> list[StateSpace]:
    """The local StateSpaces of the T-S sector model (Tables 5.1 and 6.1 by default)."""
    return [
        v.state_space(stroke_limit, tyre_rows=tyre_rows)
        for v in fuzzy_vertices(model, ranges, rules)
    ]


def sampled_plants(
    model: _Vehicle,
    intervals: dict,
    count: int,
    seed: int = 0,
    stroke_limit=0.08,
    tyre_rows="physical",
) -> list[StateSpace]:
    """``count`` StateSpaces with each mass of ``intervals`` drawn uniformly in its interval
    (numpy's default generator with ``seed``; the same seed gives the same plants), for Monte
    Carlo over the polytope's interior: ``synthesis.certified_bound_samples``."""
    ranges = _intervals(model, intervals)
    if not isinstance(count, int) or count < 1:
        raise ModelError(f"count: expected a positive integer, got {count!r}")
    rng = np.random.default_rng(seed)
    draws = rng.uniform(
        [lo for _, lo, _ in ranges], [hi for _, _, hi in ranges], (count, len(ranges))
    )
    return [
        _vertex_model(model, {name: float(v) for (name, _, _), v in zip(ranges, row)}).state_space(
            stroke_limit, tyre_rows=tyre_rows
        )
        for row in draws
    ]
